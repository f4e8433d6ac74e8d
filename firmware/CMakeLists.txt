# Offline host build of the firmware core (what `make test` uses):
# the core library, its GoogleTest unit tests, and the generated MAVLink headers.
cmake_minimum_required(VERSION 3.16)
project(asv_firmware C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
get_filename_component(ASV_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)  # optimised, as on the boat
endif()

option(ASV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
set(ASV_PYTHON "python3" CACHE FILEPATH "Python with pymavlink, for mavgen")

add_compile_options(-Wall -Wextra -Wshadow -Wdouble-promotion -Werror=return-type)
option(ASV_FUZZ "Build the libFuzzer targets (clang only)" OFF)
if(ASV_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage feedback from the core too, not just the targets
endif()
if(ASV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)  # a finding fails the run
  add_link_options(-fsanitize=address,undefined)
endif()

# MAVLink C headers from protocol/asv.xml (build output, never committed).
set(ASV_MAVLINK_DIR "${CMAKE_CURRENT_BINARY_DIR}/mavlink")
add_custom_command(
  OUTPUT "${ASV_MAVLINK_DIR}/asv/mavlink.h"
  COMMAND "${ASV_PYTHON}" "${ASV_ROOT}/tools/gen_mavlink.py" --lang C --out "${ASV_MAVLINK_DIR}"
  DEPENDS "${ASV_ROOT}/protocol/asv.xml" "${ASV_ROOT}/tools/gen_mavlink.py"
  COMMENT "mavgen: protocol/asv.xml -> C headers")
add_custom_target(asv_mavlink DEPENDS "${ASV_MAVLINK_DIR}/asv/mavlink.h")

file(GLOB ASV_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/lib/*/src/*.cpp")
add_library(asv_core STATIC ${ASV_CORE_SOURCES})
file(GLOB ASV_CORE_DIRS LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/lib/*/src")
target_include_directories(asv_core PUBLIC ${ASV_CORE_DIRS})
# Generated code: its own warnings are not ours to fix.
target_include_directories(asv_core SYSTEM PUBLIC "${ASV_MAVLINK_DIR}" "${ASV_MAVLINK_DIR}/asv")
add_dependencies(asv_core asv_mavlink)

enable_testing()
# The unit tests need GoogleTest (make test installs it); the SITL alone (make demo) does not.
find_package(GTest)
if(GTest_FOUND)
  file(GLOB ASV_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test/test_*.cpp")
  add_executable(asv_unit_tests ${ASV_TEST_SOURCES})
  target_link_libraries(asv_unit_tests PRIVATE asv_core GTest::gtest_main)
  target_compile_definitions(asv_unit_tests PRIVATE ASV_ROOT="${ASV_ROOT}")
  include(GoogleTest)
  gtest_discover_tests(asv_unit_tests)
elseif(ASV_REQUIRE_TESTS)
  message(FATAL_ERROR "GoogleTest not found: install libgtest-dev (make firmware-deps)")
else()
  message(STATUS "GoogleTest not found: building without asv_unit_tests")
endif()

# SITL: the real core on a POSIX HAL (pty companion link, UDP world port).
add_executable(asv_sitl sitl/sitl_main.cpp)
target_link_libraries(asv_sitl PRIVATE asv_core util)

# The board layer (hal/esp32 + src/main.cpp) compiled against firmware/esp32_api, the
# Arduino-ESP32 2.0.17 / ArduinoJson 7 API declared for the host: an API slip in the code
# no host test runs fails the build here (objects only, never linked; no ESP32 toolchain needed).
add_library(asv_esp32_api_check OBJECT hal/esp32/Esp32Hal.cpp src/main.cpp)
target_include_directories(asv_esp32_api_check BEFORE PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/esp32_api" "${CMAKE_CURRENT_SOURCE_DIR}/hal/esp32")
target_link_libraries(asv_esp32_api_check PRIVATE asv_core)
target_compile_definitions(asv_esp32_api_check PRIVATE ARDUINO=10819 ESP32=1 ARDUINO_ARCH_ESP32=1)
target_compile_options(asv_esp32_api_check PRIVATE -Werror -Wno-missing-field-initializers)
set_target_properties(asv_esp32_api_check PROPERTIES CXX_EXTENSIONS ON)  # gnu++17, as platformio.ini builds it

# Benchmark of one control period (instructions under callgrind, heap allocations after init).
add_executable(asv_bench_tick bench/bench_tick.cpp)
target_link_libraries(asv_bench_tick PRIVATE asv_core)
target_link_options(asv_bench_tick PRIVATE -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc)

# libFuzzer targets for every parser (clang only: configure with
# CXX=clang++-14 -DASV_FUZZ=ON, usually together with -DASV_SANITIZE=ON).
if(ASV_FUZZ)
  foreach(target gnss sbes link vehicle)
    add_executable(fuzz_${target} fuzz/fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE asv_core)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
