# The engine's C++ unit tests, a project of their own: tests/cpp/test_cpp_units.py configures it in
# a temporary folder (cmake -S cpp/tests -B ...), so that Eigen and OpenMP are found the way the
# engine's build finds them, on any machine, and runs it with ctest.
cmake_minimum_required(VERSION 3.18)
project(relsph_cpp_tests LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP COMPONENTS CXX)

set(RELSPH_CPP ${CMAKE_CURRENT_SOURCE_DIR}/..)
enable_testing()

# Each unit test twice: with OpenMP threads (where the compiler has them) and serial (the
# engine of cpp/include/relsph/parallel.hpp, #pragma omp ignored). A test takes one argument,
# a scratch folder of its own.
function(relsph_unit_test name)
  foreach(variant openmp serial)
    set(target ${name}_${variant})
    add_executable(${target} ${name}.cpp ${ARGN})
    target_include_directories(${target} PRIVATE ${RELSPH_CPP}/include)
    target_link_libraries(${target} PRIVATE Eigen3::Eigen)
    target_compile_options(${target} PRIVATE -Wall -Wextra -ffp-contract=off)  # as the engine (CMakeLists.txt)
    if(variant STREQUAL "openmp" AND OpenMP_CXX_FOUND)
      target_link_libraries(${target} PRIVATE OpenMP::OpenMP_CXX)
    else()
      target_compile_options(${target} PRIVATE -Wno-unknown-pragmas)
    endif()
    set(scratch ${CMAKE_CURRENT_BINARY_DIR}/scratch/${target})
    file(MAKE_DIRECTORY ${scratch})
    add_test(NAME ${target} COMMAND ${target} ${scratch})
  endforeach()
endfunction()

relsph_unit_test(test_sources ${RELSPH_CPP}/src/sources.cpp)
relsph_unit_test(test_pair_loop)
relsph_unit_test(test_pair_terms)
relsph_unit_test(test_particle_update)
