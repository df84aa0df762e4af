# Shared build helpers for every part of the project.

# Warnings for every project target (not for generated code).
function(p3_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
endfunction()

# p3_library(NAME SOURCES ... [DEPS ...]) : a static library with include dir "include".
function(p3_library name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${A_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  p3_warnings(${name})
endfunction()

# p3_executable(NAME SOURCES ... [DEPS ...]) : lands in build/bin.
function(p3_executable name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS})
  p3_warnings(${name})
endfunction()

# p3_gtest(NAME SOURCES ... DEPS ... LABELS ... [TIMEOUT s]) : one GoogleTest binary, one
# ctest entry per test binary. LABELS is required (unit, dds, interop, replay, gnss, lidar,
# sim, fusion, realdata). Tests run with the source dir as working directory and get
# P3_SHARED_DATA_DIR and P3_BIN_DIR in their environment.
# SANITIZED_TIMEOUT replaces the tripled TIMEOUT in the sanitizer build (simulation-heavy tests).
function(p3_gtest name)
  cmake_parse_arguments(A "" "TIMEOUT;SANITIZED_TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT A_LABELS)
    message(FATAL_ERROR "p3_gtest(${name}): LABELS is required")
  endif()
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  set(sanitized_env "")
  if(P3_SANITIZE)
    math(EXPR A_TIMEOUT "${A_TIMEOUT} * 3")  # sanitized binaries run 2-5x slower
    if(A_SANITIZED_TIMEOUT)
      set(A_TIMEOUT ${A_SANITIZED_TIMEOUT})
    endif()
    set(sanitized_env ";P3_SANITIZED=1")  # lets real-time tests slow their clock (see tests)
  endif()
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main Threads::Threads)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  p3_warnings(${name})
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS "${A_LABELS}" TIMEOUT ${A_TIMEOUT}
    ENVIRONMENT "P3_SHARED_DATA_DIR=${P3_SHARED_DATA_DIR};P3_BIN_DIR=${CMAKE_BINARY_DIR}/bin;P3_SOURCE_DIR=${CMAKE_SOURCE_DIR}${sanitized_env}")
endfunction()

# p3_script_test(NAME COMMAND ... LABELS ...) : a test driven by a shell/node script.
function(p3_script_test name)
  cmake_parse_arguments(A "" "TIMEOUT" "COMMAND;LABELS" ${ARGN})
  if(NOT A_LABELS)
    message(FATAL_ERROR "p3_script_test(${name}): LABELS is required")
  endif()
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  if(P3_SANITIZE)
    math(EXPR A_TIMEOUT "${A_TIMEOUT} * 3")  # sanitized binaries run 2-5x slower
  endif()
  add_test(NAME ${name} COMMAND ${A_COMMAND} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS "${A_LABELS}" TIMEOUT ${A_TIMEOUT}
    ENVIRONMENT "P3_SHARED_DATA_DIR=${P3_SHARED_DATA_DIR};P3_BIN_DIR=${CMAKE_BINARY_DIR}/bin;P3_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endfunction()

# p3_bench(NAME SOURCES ... DEPS ...) : a Google Benchmark binary in build/bin (not a test).
function(p3_bench name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  if(NOT TARGET benchmark::benchmark)
    return()
  endif()
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS} benchmark::benchmark Threads::Threads)
  p3_warnings(${name})
endfunction()

# Adds every <kind>/<part>/CMakeLists.txt selected by P3_PARTS, then tests/<part>/ if present.
function(p3_add_parts kind)
  file(GLOB entries RELATIVE ${CMAKE_SOURCE_DIR}/${kind} ${CMAKE_SOURCE_DIR}/${kind}/*)
  list(SORT entries)
  foreach(part ${entries})
    if(NOT EXISTS ${CMAKE_SOURCE_DIR}/${kind}/${part}/CMakeLists.txt)
      continue()
    endif()
    if(NOT P3_PARTS STREQUAL "all" AND NOT part IN_LIST P3_PARTS)
      continue()
    endif()
    add_subdirectory(${kind}/${part})
    if(EXISTS ${CMAKE_SOURCE_DIR}/tests/${part}/CMakeLists.txt)
      add_subdirectory(tests/${part} ${CMAKE_BINARY_DIR}/tests_${part})
    endif()
  endforeach()
endfunction()

# p3_strip_usr_include(TARGET ...) : imported targets (Ceres, glog, gflags on Debian 12) that
# list /usr/include as an interface include dir would put "-isystem /usr/include" before the
# compiler's own headers, which breaks libstdc++'s #include_next <math.h>. Drops that entry.
function(p3_strip_usr_include)
  foreach(t ${ARGN})
    if(TARGET ${t})
      get_target_property(dirs ${t} INTERFACE_INCLUDE_DIRECTORIES)
      if(dirs)
        list(REMOVE_ITEM dirs /usr/include)
        set_target_properties(${t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${dirs}")
      endif()
    endif()
  endforeach()
endfunction()
