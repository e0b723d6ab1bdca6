# Hardware backends (firmware/hal/linux, firmware/hal/ardrone2, the ardrone2 loops in
# firmware/app) against test doubles of the drone's devices.

add_library(sp_hal_fakes STATIC fakes.cpp fake_devices.cpp)
target_include_directories(sp_hal_fakes PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(sp_hal_fakes PRIVATE ${SP_WARNINGS})
target_link_libraries(sp_hal_fakes PUBLIC sp_hal_ardrone2 sp_hal_linux sp_sensors sp_eigen)

sp_test(test_hal_linux
  SOURCES test_v4l2_abi.cpp test_v4l2_camera.cpp test_device_ops.cpp test_i2c_battery.cpp
  DEPS sp_hal_fakes)
sp_test(test_hal_ardrone2
  SOURCES test_gpio.cpp test_navboard_link.cpp test_motor_link.cpp
  DEPS sp_hal_fakes)
sp_test(test_hardware_loop
  SOURCES test_hardware_loop.cpp test_camera_threads.cpp
  DEPS sp_app_ardrone2 sp_hal_fakes)
if(TARGET sp_hal_libcamera)
  sp_test(test_libcamera SOURCES test_libcamera.cpp DEPS sp_hal_libcamera HOST_ONLY)
endif()

# File-local names here clash with a neighbour's in a unity batch (see sp_no_unity).
sp_no_unity(test_motor_link.cpp)
