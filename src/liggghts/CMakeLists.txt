# fix wet/bridge for Debian's LIGGGHTS 3.8.0, built against the installed library
# (no LIGGGHTS rebuild): build/libwetbridge_liggghts.so and build/wetbridge-liggghts.
cmake_minimum_required(VERSION 3.13)
project(wetbridge_liggghts CXX)
set(CMAKE_CXX_STANDARD 11)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(MPI REQUIRED COMPONENTS CXX)
find_path(LIGGGHTS_INCLUDE lammps.h PATHS /usr/include/liggghts REQUIRED)
find_library(LIGGGHTS_LIB liggghts REQUIRED)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_library(wetbridge_liggghts SHARED fix_wet_bridge.cpp wet_bridge_simd.cpp wetbridge_api.cpp
            fix_wetbridge_gas.cpp fix_wetbridge_impacts.cpp)
# model C's batched forces: this file only, AVX2 (no FMA); called only where the CPU has AVX2
set_source_files_properties(wet_bridge_simd.cpp PROPERTIES COMPILE_OPTIONS -mavx2)
# LAMMPS_SMALLBIG as in the Debian build; SUPERQUADRIC/NONSPHERICAL stay undefined
target_compile_definitions(wetbridge_liggghts PUBLIC LAMMPS_SMALLBIG)
target_include_directories(wetbridge_liggghts PUBLIC ${LIGGGHTS_INCLUDE})
# libmvec (glibc's vector math, part of libc6): model C's batched forces (simd yes)
target_link_libraries(wetbridge_liggghts PUBLIC ${LIGGGHTS_LIB} MPI::MPI_CXX mvec)
# -O3 -fno-math-errno: no errno stores, sqrt inlined; no -ffast-math or -march=native (results stay
# IEEE-exact and bitwise reproducible over ranks, and the library runs on any x86-64 CPU)
target_compile_options(wetbridge_liggghts PRIVATE -O3 -fno-math-errno -g -Wall -Wno-unused-parameter)

add_executable(wetbridge-liggghts driver.cpp)
target_link_libraries(wetbridge-liggghts PRIVATE wetbridge_liggghts)
set_target_properties(wetbridge-liggghts PROPERTIES BUILD_RPATH ${CMAKE_BINARY_DIR})
