# Examples built against the same target a downstream project links (gazectl::gazectl).
foreach(example 01_look_at 02_control_tick)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE gazectl::gazectl)
  add_test(NAME example_${example} COMMAND ${example})
endforeach()

# A downstream project: install gazectl into a scratch prefix, then configure, build and run a
# consumer that finds it with find_package(gazectl).
add_test(NAME downstream_find_package
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/downstream
                 -DCMAKE_PREFIX_PATH=${CMAKE_PREFIX_PATH} -DGENERATOR=${CMAKE_GENERATOR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run.cmake)
