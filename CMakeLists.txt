cmake_minimum_required(VERSION 3.20)
project(exshade VERSION 0.1.0 LANGUAGES CXX)

# exshade: exaggerated shading for volumetric data on OpenVDB. See README.md and docs/.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(cmake/Dependencies.cmake)

add_compile_options(-Wall -Wextra -Wno-deprecated-declarations)

# The renderer's normal pack holds half floats; F16C converts 4 of them in one instruction. The
# build uses it when the building machine has it, and the binary then needs a CPU with AVX and
# F16C (most x86-64 since 2012, not every Pentium, Celeron or Atom): build with
# -DEXSHADE_F16C=OFF for other machines, which gives the portable integer conversion. Either way
# the results are the same bits, and no fused multiply-add is turned on (-mf16c implies AVX, not FMA).
include(CheckCXXSourceRuns)
if(NOT DEFINED EXSHADE_F16C AND NOT CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  check_cxx_source_runs("int main() { return __builtin_cpu_supports(\"f16c\") ? 0 : 1; }" EXSHADE_HOST_HAS_F16C)
endif()
option(EXSHADE_F16C "Use F16C instructions for the normal pack's half floats (default: when this machine has them)"
       ${EXSHADE_HOST_HAS_F16C})
# (the sources that get -mf16c are named where they are built: lib/ and tests/)

# Sanitizer and fuzzing builds (scripts/sanitize.sh, docs/FUZZING.md); both off by default, so the
# normal build is unchanged. EXSHADE_SANITIZE instruments everything with ASan + UBSan;
# EXSHADE_FUZZ (clang only) adds libFuzzer coverage and builds the harnesses in fuzz/.
option(EXSHADE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EXSHADE_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang; implies EXSHADE_SANITIZE)" OFF)
if(EXSHADE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "EXSHADE_FUZZ needs clang (configure with CXX=clang++)")
  endif()
  set(EXSHADE_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(EXSHADE_SANITIZE)
  set(EXSHADE_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  # -O1 and line tables only (after the build type's -O2 -g, so they win): half the compile time
  # of -O2 -g under the sanitizers, and reports still name every file and line
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_compile_options(${EXSHADE_SAN_FLAGS} -O1 -gline-tables-only)
  else()
    add_compile_options(${EXSHADE_SAN_FLAGS} -O1 -g1)
  endif()
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # TBB's headers tag pointers on purpose (see the file): not instrumented
    add_compile_options(-fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/fuzz/sanitizer-ignorelist.txt)
  endif()
  add_link_options(${EXSHADE_SAN_FLAGS})
endif()

add_subdirectory(lib)
add_subdirectory(grids)
add_subdirectory(tools)

if(EXSHADE_FUZZ)
  add_subdirectory(fuzz)
endif()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
