# An aarwake native FMU's binary, e.g. AARWakeNative.{so,dylib,dll}, from its C sources.
#
# The same file is in fmu_src/native/ and in the FMU's sources/ (docs/native_build.md):
#
#     cmake -S sources -B build -DCMAKE_BUILD_TYPE=Release
#     cmake --build build --config Release
#     cmake --install build --config Release --prefix .    # -> binaries/<platform>/<model identifier>.<ext>
#
# Linux, macOS and Windows (MSVC, MinGW). C99, libc and libm only (and the platform's threads
# for the shared table's lock). The two generated headers (aarwake_native_variables.h and
# aarwake_awt_layout.h) are in sources/ beside the .c files; building from fmu_src/native/ needs
# them from a build (AARWAKE_GENERATED_DIR).
cmake_minimum_required(VERSION 3.13)
project(AARWakeNative LANGUAGES C)

set(AARWAKE_GENERATED_DIR "${CMAKE_CURRENT_SOURCE_DIR}" CACHE PATH
    "folder of the generated headers aarwake_native_variables.h and aarwake_awt_layout.h")
# the library is named after the model identifier, which the generated header states
set(AARWAKE_DEFAULT_IDENTIFIER AARWakeNative)
if(EXISTS "${AARWAKE_GENERATED_DIR}/aarwake_native_variables.h")
  file(STRINGS "${AARWAKE_GENERATED_DIR}/aarwake_native_variables.h" AARWAKE_ID_LINE
       REGEX "^#define AW_MODEL_IDENTIFIER \"[A-Za-z_][A-Za-z0-9_]*\"$")
  if(AARWAKE_ID_LINE)
    string(REGEX REPLACE "^#define AW_MODEL_IDENTIFIER \"(.*)\"$" "\\1" AARWAKE_DEFAULT_IDENTIFIER "${AARWAKE_ID_LINE}")
  endif()
endif()
set(AARWAKE_MODEL_IDENTIFIER ${AARWAKE_DEFAULT_IDENTIFIER} CACHE STRING "the FMU's model identifier, the library's name")
set(AARWAKE_FUNCTION_PREFIX "" CACHE STRING
    "FMI2_FUNCTION_PREFIX (e.g. AARWakeNative_) for a source FMU linked beside others; empty: the fmi2 names")
option(AARWAKE_TEST_HOOKS "export the shared-table counts the tests read (never in an FMU you ship)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

# One model (aarwake_<model>_model.c, aarwake_model_api.h) with one glue (aarwake_fmi2.c or
# aarwake_fmi3.c) and the files they share. An FMU's sources/ hold only its own model and glue, so
# the defaults find them; fmu_src/native/ holds all of them (then the defaults are point and 2).
set(AARWAKE_MODEL "" CACHE STRING "the model: point (AARWakeNative), loads (AARWakeLoadsNative); empty: the one present")
set(AARWAKE_FMI_VERSION "" CACHE STRING "2 or 3; empty: the version whose glue is present (2 if both are)")
file(GLOB AARWAKE_ALL_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/*.c")
file(GLOB AARWAKE_MODEL_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/aarwake_*_model.c")
if(NOT AARWAKE_MODEL)
  list(LENGTH AARWAKE_MODEL_SOURCES AARWAKE_N_MODELS)
  if(AARWAKE_N_MODELS EQUAL 1)
    get_filename_component(AARWAKE_MODEL "${AARWAKE_MODEL_SOURCES}" NAME_WE)
    string(REGEX REPLACE "^aarwake_(.*)_model$" "\\1" AARWAKE_MODEL "${AARWAKE_MODEL}")
  else()
    set(AARWAKE_MODEL point)
  endif()
endif()
if(NOT AARWAKE_FMI_VERSION)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/aarwake_fmi2.c")
    set(AARWAKE_FMI_VERSION 2)
  else()
    set(AARWAKE_FMI_VERSION 3)
  endif()
endif()
if(NOT AARWAKE_FMI_VERSION MATCHES "^[23]$")
  message(FATAL_ERROR "AARWAKE_FMI_VERSION is ${AARWAKE_FMI_VERSION}: 2 or 3")
endif()
# the glue of a version is aarwake_fmiN.c and its aarwake_fmiN_*.c
file(GLOB AARWAKE_GLUE_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/aarwake_fmi[0-9]*.c")
file(GLOB AARWAKE_OWN_GLUE_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/aarwake_fmi${AARWAKE_FMI_VERSION}_*.c")
set(AARWAKE_SOURCES ${AARWAKE_ALL_SOURCES})
list(REMOVE_ITEM AARWAKE_SOURCES ${AARWAKE_MODEL_SOURCES} ${AARWAKE_GLUE_SOURCES})
list(APPEND AARWAKE_SOURCES ${AARWAKE_OWN_GLUE_SOURCES})
foreach(AARWAKE_NEEDED aarwake_${AARWAKE_MODEL}_model.c aarwake_fmi${AARWAKE_FMI_VERSION}.c)
  if(NOT EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${AARWAKE_NEEDED}")
    message(FATAL_ERROR "${AARWAKE_NEEDED} is not in ${CMAKE_CURRENT_SOURCE_DIR} (AARWAKE_MODEL ${AARWAKE_MODEL}, "
                        "AARWAKE_FMI_VERSION ${AARWAKE_FMI_VERSION})")
  endif()
  list(APPEND AARWAKE_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/${AARWAKE_NEEDED}")
endforeach()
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
  # a call of an undeclared function is an error: as a warning it builds a library whose symbol is missing at load
  target_compile_options(aarwake_native PRIVATE -Wall -Wextra -Werror=implicit-function-declaration)
endif()
if(AARWAKE_FUNCTION_PREFIX)
  target_compile_definitions(aarwake_native PRIVATE FMI${AARWAKE_FMI_VERSION}_FUNCTION_PREFIX=${AARWAKE_FUNCTION_PREFIX})
endif()
if(AARWAKE_TEST_HOOKS)
  target_compile_definitions(aarwake_native PRIVATE AW_TEST_HOOKS)
endif()

# the FMU's binaries folder of this platform: FMI 2.0 linux64, darwin64, win64, ...; FMI 3.0
# <architecture>-<system>: x86_64-linux, aarch64-darwin, x86_64-windows, ...
if(CMAKE_SIZEOF_VOID_P EQUAL 8)
  set(AARWAKE_BITS 64)
else()
  set(AARWAKE_BITS 32)
endif()
if(AARWAKE_FMI_VERSION EQUAL 2)
  if(WIN32)
    set(AARWAKE_PLATFORM win${AARWAKE_BITS})
  elseif(APPLE)
    set(AARWAKE_PLATFORM darwin${AARWAKE_BITS})
  else()
    set(AARWAKE_PLATFORM linux${AARWAKE_BITS})
  endif()
else()
  string(TOLOWER "${CMAKE_SYSTEM_PROCESSOR}" AARWAKE_CPU)
  if(AARWAKE_CPU MATCHES "^(x86_64|amd64)$")
    set(AARWAKE_CPU x86_64)
  elseif(AARWAKE_CPU MATCHES "^(aarch64|arm64)$")
    set(AARWAKE_CPU aarch64)
  elseif(AARWAKE_CPU MATCHES "^(i.86|x86)$")
    set(AARWAKE_CPU x86)
  endif()
  if(WIN32)
    set(AARWAKE_PLATFORM ${AARWAKE_CPU}-windows)
  elseif(APPLE)
    set(AARWAKE_PLATFORM ${AARWAKE_CPU}-darwin)
  else()
    set(AARWAKE_PLATFORM ${AARWAKE_CPU}-linux)
  endif()
endif()
install(TARGETS aarwake_native
  LIBRARY DESTINATION "binaries/${AARWAKE_PLATFORM}"
  RUNTIME DESTINATION "binaries/${AARWAKE_PLATFORM}"
  ARCHIVE DESTINATION "binaries/${AARWAKE_PLATFORM}/lib")
