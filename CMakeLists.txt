cmake_minimum_required(VERSION 3.18)
project(yade_ext VERSION 0.1.0 LANGUAGES CXX)

option(YADE_EXT_OPENMP "Build with OpenMP (deterministic parallel loops)" ON)
option(YADE_EXT_TESTS "Build GoogleTest tests" ON)
option(YADE_EXT_BENCH "Build Google Benchmark microbenchmarks" ON)
option(YADE_EXT_NATIVE "Tune for this CPU (-march=native)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# No -ffast-math: bitwise determinism and IEEE NaN checks (blow-up guard) rely on strict FP.
add_compile_options(-Wall -Wextra)
# std::sqrt without the errno branch (and libm call) for negative arguments. IEEE results unchanged.
add_compile_options(-fno-math-errno)
# Debug symbols cost nothing at run time and make perf/callgrind profiles readable.
add_compile_options(-g)
if(YADE_EXT_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel IOXML)
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python used by the module and the tests")
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
find_package(pybind11 REQUIRED CONFIG)
if(YADE_EXT_OPENMP)
  find_package(OpenMP REQUIRED)
endif()

enable_testing()
add_subdirectory(yade_ext)
if(YADE_EXT_TESTS)
  add_subdirectory(tests/cpp)
endif()
if(YADE_EXT_BENCH)
  add_subdirectory(bench)
endif()

# The Python tests run through ctest too, so `ctest` is the one entry point.
add_test(NAME pytest
  COMMAND ${Python3_EXECUTABLE} -m pytest -q ${CMAKE_SOURCE_DIR}/tests/python
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(pytest PROPERTIES TIMEOUT 900)
