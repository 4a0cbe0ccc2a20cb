# The aarwake native FMU's binary, AARWakeNative.{so,dylib,dll}, from its C sources.
#
# The same file is in fmu_src/native/ and in the FMU's sources/ (docs/native_build.md):
#
#     cmake -S sources -B build -DCMAKE_BUILD_TYPE=Release
#     cmake --build build --config Release
#     cmake --install build --config Release --prefix .    # -> binaries/<platform>/AARWakeNative.<ext>
#
# Linux, macOS and Windows (MSVC, MinGW). C99, libc and libm only (and the platform's threads
# for the shared table's lock). The two generated headers (aarwake_native_variables.h and
# aarwake_awt_layout.h) are in sources/ beside the .c files; building from fmu_src/native/ needs
# them from a build (AARWAKE_GENERATED_DIR).
cmake_minimum_required(VERSION 3.13)
project(AARWakeNative LANGUAGES C)

set(AARWAKE_MODEL_IDENTIFIER AARWakeNative CACHE STRING "the FMU's model identifier, the library's name")
set(AARWAKE_GENERATED_DIR "${CMAKE_CURRENT_SOURCE_DIR}" CACHE PATH
    "folder of the generated headers aarwake_native_variables.h and aarwake_awt_layout.h")
set(AARWAKE_FUNCTION_PREFIX "" CACHE STRING
    "FMI2_FUNCTION_PREFIX (e.g. AARWakeNative_) for a source FMU linked beside others; empty: the fmi2 names")
option(AARWAKE_TEST_HOOKS "export the shared-table counts the tests read (never in an FMU you ship)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

file(GLOB AARWAKE_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/*.c")
add_library(aarwake_native SHARED ${AARWAKE_SOURCES})
set_target_properties(aarwake_native PROPERTIES
  OUTPUT_NAME "${AARWAKE_MODEL_IDENTIFIER}"
  PREFIX ""                    # FMI names the binary after the model identifier, no "lib"
  C_STANDARD 99
  C_STANDARD_REQUIRED ON
  C_EXTENSIONS OFF
  C_VISIBILITY_PRESET hidden   # only the FMI functions (FMI2_Export) are exported
  POSITION_INDEPENDENT_CODE ON)
target_include_directories(aarwake_native PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}" "${AARWAKE_GENERATED_DIR}")

set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)
target_link_libraries(aarwake_native PRIVATE Threads::Threads)
if(NOT WIN32)
  # libm: sin, cos (which GCC merges into sincos), hypot; without it the library has undefined symbols
  target_link_libraries(aarwake_native PRIVATE m)
endif()

if(MSVC)
  target_compile_options(aarwake_native PRIVATE /W3)
  target_compile_definitions(aarwake_native PRIVATE _CRT_SECURE_NO_WARNINGS)
else()
  target_compile_options(aarwake_native PRIVATE -Wall -Wextra)
endif()
if(AARWAKE_FUNCTION_PREFIX)
  target_compile_definitions(aarwake_native PRIVATE FMI2_FUNCTION_PREFIX=${AARWAKE_FUNCTION_PREFIX})
endif()
if(AARWAKE_TEST_HOOKS)
  target_compile_definitions(aarwake_native PRIVATE AW_TEST_HOOKS)
endif()

# the FMU's binaries folder of this platform (FMI 2.0: linux64, darwin64, win64, ...)
if(CMAKE_SIZEOF_VOID_P EQUAL 8)
  set(AARWAKE_BITS 64)
else()
  set(AARWAKE_BITS 32)
endif()
if(WIN32)
  set(AARWAKE_PLATFORM win${AARWAKE_BITS})
elseif(APPLE)
  set(AARWAKE_PLATFORM darwin${AARWAKE_BITS})
else()
  set(AARWAKE_PLATFORM linux${AARWAKE_BITS})
endif()
install(TARGETS aarwake_native
  LIBRARY DESTINATION "binaries/${AARWAKE_PLATFORM}"
  RUNTIME DESTINATION "binaries/${AARWAKE_PLATFORM}"
  ARCHIVE DESTINATION "binaries/${AARWAKE_PLATFORM}/lib")
