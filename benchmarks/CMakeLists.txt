# C++ latency benchmark of the gaze IK (configure with -DGAZECTL_BUILD_BENCHMARKS=ON).
add_executable(bench_ik bench_ik.cpp)
target_link_libraries(bench_ik PRIVATE gazectl::gazectl)
target_compile_definitions(bench_ik PRIVATE NDEBUG)
if(NOT MSVC)
  target_compile_options(bench_ik PRIVATE -O3)
endif()
