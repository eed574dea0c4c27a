# The native core, uvms_pin._native (cpp/): built by scikit-build-core (pyproject.toml) against the C++
# API of the pin wheel, whose headers and CMake package ship in <site-packages>/cmeel.prefix.
cmake_minimum_required(VERSION 3.18)
project(uvms_pin_native LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
# the cmeel prefix of the Python that builds (in an isolated build, the build environment's)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import os, sys; print(next(p for p in (os.path.join(s, 'cmeel.prefix') for s in sys.path) if os.path.isdir(p)))"
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
list(PREPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
find_package(pinocchio 4.1 CONFIG REQUIRED)
find_package(nanobind CONFIG REQUIRED)

# one translation unit per concern; Pinocchio's algorithms come compiled from libpinocchio_default
# NOMINSIZE: nanobind optimises for size (-Os) by default, which costs the dynamics a factor of two
nanobind_add_module(_native NB_STATIC NOMINSIZE cpp/bindings.cpp cpp/plant.cpp cpp/fluid.cpp cpp/cholesky.cpp cpp/regions.cpp
                    cpp/model_io.cpp cpp/currents.cpp cpp/task_space.cpp cpp/bind_plant.cpp
                    cpp/thrusters.cpp cpp/fins.cpp cpp/allocation.cpp cpp/actuation.cpp cpp/bind_actuation.cpp
                    cpp/loop.cpp cpp/dop853.cpp cpp/record.cpp cpp/root.cpp cpp/run.cpp cpp/bind_loop.cpp
                    cpp/callback_loop.cpp cpp/bind_callback.cpp)
target_link_libraries(_native PRIVATE pinocchio::pinocchio_default)
# ProxQP's dense solver is header-only (the proxsuite wheel's headers, in the same cmeel prefix); its CMake
# target would pull cereal and OpenMP in for serialization and the Python batch API, which are not used here
target_include_directories(_native PRIVATE "${CMEEL_PREFIX}/include")
# find libpinocchio in the installed pin wheel, beside uvms_pin in site-packages
set_target_properties(_native PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib")
install(TARGETS _native LIBRARY DESTINATION uvms_pin)
