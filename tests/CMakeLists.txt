add_subdirectory(support)

# Unit tests mirror the source tree: tests/firmware/<module>, tests/host/<module>.
foreach(dir common hal sensors estimation vision control link log app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/${dir}/CMakeLists.txt)
    add_subdirectory(firmware/${dir})
  endif()
endforeach()

if(SP_BUILD_HOST)
  foreach(dir common link tools vision sim calibrate depth detect guidance service log replay deploy)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/host/${dir}/CMakeLists.txt)
      add_subdirectory(host/${dir})
    endif()
  endforeach()
  foreach(dir integration mission e2e deploy)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endif()

if(SP_FUZZ)
  add_subdirectory(fuzz)
endif()

# Benchmarks time themselves on the host and are costed in instructions on ARM; under the
# sanitizers they would measure nothing useful, so host-asan does not build them.
if(NOT SP_SANITIZE)
  add_subdirectory(bench)
endif()
