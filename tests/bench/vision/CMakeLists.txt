# Vision kernel benchmarks (bench_vision OP N; see bench_vision.cpp for the operations and images).
# On the drone preset each operation is costed in ARM instructions with arm-icount. Budgets:
#   - FAST + NMS on 640x360: the issue's target, <= 1.5 M with NEON and >= 3x fewer than portable;
#   - the others are regression guards about 25% above the cost measured when they were written
#     (docs/vision.md lists the measurements); they are not targets.
sp_bench(bench_vision SOURCES bench_vision.cpp DEPS sp_vision)
target_compile_definitions(bench_vision PRIVATE SP_BINARY_DIR="${CMAKE_BINARY_DIR}")
if(TARGET vision_fixtures)
  add_dependencies(bench_vision vision_fixtures)
endif()

# Target: FAST-9 + NMS (+ bucketing) on 640x360, threshold 20, with NEON.
sp_icount_budget(NAME icount_vision_fast_neon_scene BENCH bench_vision OP fast_neon_scene N 8 BUDGET 1500000)
if(EXISTS ${SP_DATA_DIR}/ardrone/sdk/front-camera-capture.pave AND TARGET vision_fixtures)
  # The same on a real AR.Drone front-camera frame (PGM fixture made at build time).
  sp_icount_budget(NAME icount_vision_fast_neon_ardrone BENCH bench_vision OP fast_neon_ardrone N 8 BUDGET 1500000)
endif()
if(EXISTS ${SP_DATA_DIR}/vo/kitti-excerpt-1/image_l/000000.png AND TARGET vision_fixtures)
  # KITTI (street, dense texture) is over the 1.5 M target: this guard only catches regressions.
  sp_icount_budget(NAME icount_vision_fast_neon_kitti_regression BENCH bench_vision OP fast_neon_kitti N 4 BUDGET 2900000)
endif()
# Target: >= 3x fewer instructions than the portable path.
set(_icount "${SP_TOOLS_DIR}/arm-icount/arm-icount")
if(SP_TARGET_ARM)
  add_test(NAME icount_vision_fast_neon_vs_portable_scene
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/icount-ratio --min 3 $<TARGET_FILE:bench_vision> fast_portable_scene fast_neon_scene 2)
  set_tests_properties(icount_vision_fast_neon_vs_portable_scene PROPERTIES
    LABELS "icount;arm" TIMEOUT 900 ENVIRONMENT "ARM_ICOUNT=${_icount}")
  if(NOT EXISTS ${_icount})
    set_tests_properties(icount_vision_fast_neon_vs_portable_scene PROPERTIES DISABLED TRUE)
  endif()
endif()

# Regression guards for the other kernels (NEON path unless said).
sp_icount_budget(NAME icount_vision_uyvy_gray_neon BENCH bench_vision OP uyvy_gray_neon N 8 BUDGET 160000)
sp_icount_budget(NAME icount_vision_uyvy_half_neon BENCH bench_vision OP uyvy_half_neon N 8 BUDGET 380000)
sp_icount_budget(NAME icount_vision_pyramid_neon BENCH bench_vision OP pyramid_neon_scene N 8 BUDGET 580000)
sp_icount_budget(NAME icount_vision_gaussian5_neon BENCH bench_vision OP gaussian5_neon_scene N 8 BUDGET 1130000)
sp_icount_budget(NAME icount_vision_shitomasi_neon BENCH bench_vision OP shitomasi_neon_scene N 400 BUDGET 560)
sp_icount_budget(NAME icount_vision_klt_neon BENCH bench_vision OP klt_neon_scene N 400 BUDGET 9600)
sp_icount_budget(NAME icount_vision_brief BENCH bench_vision OP brief_portable_scene N 400 BUDGET 2400)
sp_icount_budget(NAME icount_vision_match256_neon BENCH bench_vision OP match256_neon N 400 BUDGET 7500)

# Motion vision of issue 6 (bench_slam OP N; see bench_slam.cpp): optical flow per bottom frame,
# SLAM tracking per front frame, keyframe insertion + local BA, and the storage of the pipeline.
# Frames come from the synthetic scenes (tests/firmware/vision) and are rendered outside the
# counted difference. Budgets are the issue's targets; the keyframe's own cost is
# cost(kf3) - 3 cost(track), which the kf3 guard bounds from above (three tracked frames included).
if(TARGET sp_vision_synthetic AND TARGET sp_vision_pipeline)
  sp_bench(bench_slam SOURCES bench_slam.cpp DEPS sp_vision_pipeline sp_vision_synthetic)
  sp_icount_budget(NAME icount_flow_floor BENCH bench_slam OP flow_floor N 8 BUDGET 2000000 FRAMES_CACHE)
  sp_icount_budget(NAME icount_slam_track BENCH bench_slam OP track N 8 BUDGET 8000000 COST 90 FRAMES_CACHE)
  # flow_stairs (0.60 M) and kf3 (57.8 M; budget 60 M + 3 x 8 M) take minutes each under
  # arm-icount, more than CI's time allows; run them by hand with scripts/icount-cost.
endif()
