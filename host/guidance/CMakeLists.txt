# sp_guidance: temporal clustering of staircase targets, the supervised-autonomy state machine,
# exploration and approach waypoints. Plain C++17 + Eigen; no I/O.
sp_host_library(sp_guidance
  SOURCES clustering.cpp approach.cpp exploration.cpp supervisor.cpp
  DEPS sp_link)

# File-local names here clash with a neighbour's in a unity batch (see sp_no_unity).
sp_no_unity(supervisor.cpp)
