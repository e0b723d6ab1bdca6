sp_test(test_service
  SOURCES test_sha1_websocket.cpp test_http.cpp test_operator_api.cpp test_server.cpp test_perception_geometry.cpp
  DEPS sp_service Threads::Threads)

# File-local names here clash with a neighbour's in a unity batch (see sp_no_unity).
sp_no_unity(test_server.cpp)
