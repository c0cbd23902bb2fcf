cmake_minimum_required(VERSION 3.18)
project(relsph LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Release: -O3, never -ffast-math (NaN checks and IEEE round-off matter for the tests).
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# No fused multiply-add contraction: GCC contracts a*b+c by default where the target has FMA
# (aarch64, or -march with FMA), which changes round-off from one machine to the next; without it
# every IEEE machine evaluates the same expressions to the same bits (libm aside).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-ffp-contract=off)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GSL REQUIRED)
# OpenMP threads where the compiler has them; without, a serial engine (cpp/include/relsph/parallel.hpp).
option(RELSPH_OPENMP "use OpenMP threads (OFF or not found: a serial engine)" ON)
if(RELSPH_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
endif()
if(NOT OpenMP_CXX_FOUND)
  message(WARNING "relsph: building a serial engine without OpenMP (one thread)")
endif()

add_subdirectory(cpp)
