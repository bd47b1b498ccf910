# A project outside Granite's tree that uses the installed package, as a user's would
# (tests/install/check_install.cmake configures it with CMAKE_PREFIX_PATH set to the prefix).
cmake_minimum_required(VERSION 3.25)
project(granite_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(granite 0.1 REQUIRED)
message(STATUS "granite ${granite_VERSION} from ${granite_DIR}")
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE granite::granite)
