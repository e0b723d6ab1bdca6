sp_test(test_service
  SOURCES test_sha1_websocket.cpp test_http.cpp test_operator_api.cpp test_server.cpp test_perception_geometry.cpp
  DEPS sp_service Threads::Threads)

