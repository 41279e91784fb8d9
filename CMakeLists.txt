cmake_minimum_required(VERSION 3.18)
project(gazectl VERSION 0.1.0 LANGUAGES CXX)

option(GAZECTL_BUILD_TESTS "Build the C++ tests (ctest) and examples" OFF)
option(GAZECTL_BUILD_BENCHMARKS "Build the C++ benchmarks" OFF)

# ISO C++17 (-std=c++17, not GCC's default gnu++17): the core needs no GNU extension. On one
# noisy machine, benchmarks/bench_ik built here gave a solve p50 of 770-1270 ns in GNU mode
# (1050-1270 in 5 of 6 runs) and 770-1050 ns in ISO mode (770-800 in 4 of 6), alternating in one
# session; built by hand with g++ -O3 the two modes timed alike, so the cause (code layout, GNU
# mode's -ffp-contract=fast) is not established.
if(NOT DEFINED CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
endif()
if(NOT DEFINED CMAKE_CXX_EXTENSIONS)
  set(CMAKE_CXX_EXTENSIONS OFF)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Eigen 3.4: a system/CMake-visible install, or PyPI's cmeel-eigen found through Python's sys.path
# (which also covers pip's isolated build environment).
find_package(Python 3.9 COMPONENTS Interpreter)
if(Python_Interpreter_FOUND)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
            "import os, sys; print(next((os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix', 'share', 'eigen3'))), ''))"
    OUTPUT_VARIABLE GAZECTL_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(GAZECTL_CMEEL_PREFIX)
    list(APPEND CMAKE_PREFIX_PATH "${GAZECTL_CMEEL_PREFIX}")
  endif()
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# MuJoCo's headers and library from the `mujoco` wheel on Python's sys.path (pip's isolated build
# environment included; pyproject.toml's build requires bring it), without importing it: the C++
# MuJoCo plant (src/sim/mujoco_plant.hpp) is built when they are found (GAZECTL_MUJOCO, ON by
# default) and left out otherwise (gazectl._sim.MUJOCO_HEADER_VERSION is then None and the Python
# plant serves). The module loads the library at run time (dlopen), so links nothing of it.
option(GAZECTL_MUJOCO "Build the C++ MuJoCo plant when MuJoCo's headers are found" ON)
set(GAZECTL_MUJOCO_DIR "")
if(GAZECTL_MUJOCO AND Python_Interpreter_FOUND AND NOT WIN32)  # the library is loaded with dlopen
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
            "import os, sys; print(next((os.path.join(p, 'mujoco') for p in sys.path if os.path.isfile(os.path.join(p, 'mujoco', 'include', 'mujoco', 'mujoco.h'))), ''))"
    OUTPUT_VARIABLE GAZECTL_MUJOCO_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
if(GAZECTL_MUJOCO_DIR)
  file(GLOB GAZECTL_MUJOCO_LIBRARY "${GAZECTL_MUJOCO_DIR}/libmujoco.so.*" "${GAZECTL_MUJOCO_DIR}/libmujoco.*.dylib")
  file(STRINGS "${GAZECTL_MUJOCO_DIR}/include/mujoco/mujoco.h" GAZECTL_MUJOCO_VERSION REGEX "#define mjVERSION_HEADER")
  message(STATUS "gazectl: the C++ MuJoCo plant, MuJoCo's headers from ${GAZECTL_MUJOCO_DIR}/include (${GAZECTL_MUJOCO_VERSION})")
else()
  message(STATUS "gazectl: MuJoCo's headers not found (or GAZECTL_MUJOCO off): no C++ MuJoCo plant")
endif()

# The core: header-only, C++17, no Python.
add_library(gazectl INTERFACE)
add_library(gazectl::gazectl ALIAS gazectl)
target_include_directories(gazectl INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:include>)
target_link_libraries(gazectl INTERFACE Eigen3::Eigen)
target_compile_features(gazectl INTERFACE cxx_std_17)

if(SKBUILD)
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(nanobind CONFIG REQUIRED)
  # The build's order (a wheel's build is its compile): the simulator's translation unit is the
  # longest, so its target comes first and compiles on a core of its own (the job pools at the end
  # of this block); nanobind's library and _core's files share the other cores.
  # The tests, examples and benchmarks are not built here (GAZECTL_BUILD_TESTS/BENCHMARKS, OFF).
  #
  # The closed-loop simulator (_sim): Pinocchio used header-only (its templates instantiated here,
  # no libpinocchio linked), from the cmeel prefix of PyPI's `libpinocchio` (`pin`'s C++ half) on
  # the build Python's sys.path (pip's isolated build environment included), found like cmeel-eigen.
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
            "import os, sys; print(next((os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isfile(os.path.join(p, 'cmeel.prefix', 'include', 'pinocchio', 'multibody.hpp'))), ''))"
    OUTPUT_VARIABLE GAZECTL_PIN_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT GAZECTL_PIN_PREFIX)
    message(FATAL_ERROR "Pinocchio's headers not found: the simulator needs PyPI's `libpinocchio` (see pyproject.toml)")
  endif()
  message(STATUS "gazectl: Pinocchio headers from ${GAZECTL_PIN_PREFIX}/include")
  # What every file of the simulator compiles with: the core, src/, Pinocchio's headers and
  # Pinocchio's own interface definitions (pinocchioTargets.cmake, without template instantiation).
  add_library(gazectl_sim_build INTERFACE)
  target_link_libraries(gazectl_sim_build INTERFACE gazectl)
  target_include_directories(gazectl_sim_build INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src ${GAZECTL_PIN_PREFIX}/include
                                                         ${GAZECTL_PIN_PREFIX}/include/pinocchio/deprecated)
  target_compile_definitions(gazectl_sim_build INTERFACE NDEBUG BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
                                                         BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12)
  if(NOT MSVC)
    target_compile_options(gazectl_sim_build INTERFACE -O3)
  endif()
  nanobind_add_module(_sim NB_STATIC src/gazectl/_sim.cpp)
  target_link_libraries(_sim PRIVATE gazectl_sim_build)
  if(GAZECTL_MUJOCO_DIR)
    target_compile_definitions(_sim PRIVATE GAZECTL_WITH_MUJOCO)
    target_include_directories(_sim PRIVATE ${GAZECTL_MUJOCO_DIR}/include)
    target_link_libraries(_sim PRIVATE ${CMAKE_DL_LIBS})
  endif()
  # The Pinocchio templates _sim uses, instantiated once in two files of their own
  # (sim/pinocchio_instances.hpp): _sim.cpp declares them extern and compiles in ~60 % of the time
  # (42.2 against 70.6 s of CPU side by side), while these compile on the cores (below).
  foreach(part model algorithms)
    add_library(_sim_pinocchio_${part} OBJECT src/gazectl/_sim_pinocchio_${part}.cpp)
    target_link_libraries(_sim_pinocchio_${part} PRIVATE gazectl_sim_build)
    set_target_properties(_sim_pinocchio_${part} PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                                    VISIBILITY_INLINES_HIDDEN ON)
    target_sources(_sim PRIVATE $<TARGET_OBJECTS:_sim_pinocchio_${part}>)
  endforeach()
  target_compile_definitions(_sim PRIVATE GAZECTL_PINOCCHIO_EXTERN)
  install(TARGETS _sim LIBRARY DESTINATION gazectl)

  nanobind_add_module(_core NB_STATIC src/gazectl/_core.cpp src/gazectl/_control.cpp src/gazectl/_dynamics.cpp
                      src/gazectl/_tick_loop.cpp)
  target_link_libraries(_core PRIVATE gazectl)
  target_compile_definitions(_core PRIVATE NDEBUG)
  if(NOT MSVC)
    target_compile_options(_core PRIVATE -O3)
  endif()
  find_package(Threads REQUIRED)
  target_link_libraries(_core PRIVATE Threads::Threads)
  install(TARGETS _core LIBRARY DESTINATION gazectl)

  # The cores: one compiler per core. Ninja's default of cores + 2 jobs made four compilers share
  # two cores, so _sim.cpp, the critical path, got half a core while the rest compiled: wheel
  # builds of one tree on a 2-core machine, one after the other, took 196.9 s (_sim.cpp alone for
  # its last 98 s) before, 146.5 s with these pools. _sim.cpp, the longest file, compiles in a pool
  # of its own; with two cores nanobind's library and the Pinocchio model follow it there, so that
  # the two cores' lanes end together, and the other files (_core's, Pinocchio's algorithms) share
  # the other cores. GAZECTL_CORES (e.g. pip install . -C cmake.define.GAZECTL_CORES=4) overrides
  # the count, for a container that reports more cores than it may use.
  if(NOT GAZECTL_CORES)
    cmake_host_system_information(RESULT GAZECTL_CORES QUERY NUMBER_OF_LOGICAL_CORES)
  endif()
  math(EXPR GAZECTL_REST_JOBS "${GAZECTL_CORES} - 1")
  if(GAZECTL_REST_JOBS LESS 1)
    set(GAZECTL_REST_JOBS 1)
  endif()
  set_property(GLOBAL APPEND PROPERTY JOB_POOLS gazectl_sim=1 gazectl_rest=${GAZECTL_REST_JOBS})
  if(GAZECTL_CORES GREATER 2)
    set(GAZECTL_SIM_SIDE gazectl_rest)
  else()
    set(GAZECTL_SIM_SIDE gazectl_sim)
  endif()
  set_property(TARGET _sim PROPERTY JOB_POOL_COMPILE gazectl_sim)
  set_property(TARGET _sim_pinocchio_model PROPERTY JOB_POOL_COMPILE ${GAZECTL_SIM_SIDE})
  set_property(TARGET _core _sim_pinocchio_algorithms PROPERTY JOB_POOL_COMPILE gazectl_rest)
  # _core's four files, and nanobind's library (which ships its own one-file form, nb_combined.cpp),
  # each compile as one translation unit (a unity build): the headers they share, the three
  # controllers above all, are then instantiated and optimised once, not once per file. _core's
  # four files side by side: 36.8 s of CPU as one unit against 59.2 s one by one (GCC 12, -O3).
  set_target_properties(_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  if(TARGET nanobind-static)
    set_property(TARGET nanobind-static PROPERTY JOB_POOL_COMPILE ${GAZECTL_SIM_SIDE})
    set_target_properties(nanobind-static PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  endif()
else()
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY include/gazectl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS gazectl EXPORT gazectlTargets)
  install(EXPORT gazectlTargets NAMESPACE gazectl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gazectl)
  configure_package_config_file(cmake/gazectlConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/gazectlConfig.cmake
                                INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gazectl)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gazectlConfigVersion.cmake
                                   COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gazectlConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/gazectlConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gazectl)
endif()

if(GAZECTL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
  add_subdirectory(examples)
endif()

if(GAZECTL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
