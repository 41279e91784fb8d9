foreach(t test_model test_ik test_alloc test_stereo test_control test_control6 test_controller)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE gazectl::gazectl)
  target_compile_options(${t} PRIVATE -Wall -Wextra $<$<STREQUAL:${t},test_alloc>:-Wno-mismatched-new-delete>
                                    $<$<STREQUAL:${t},test_control6>:-Wno-mismatched-new-delete>)
  add_test(NAME ${t} COMMAND ${t})
endforeach()
