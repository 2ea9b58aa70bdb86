# A project outside stylefill's build that uses an installed stylefill, as a user's
# would: find_package, the stylefill::stylefill target, the public headers. ctest's
# "install: ..." test installs into a temporary prefix, then configures, builds and
# runs this against it (CMAKE_PREFIX_PATH=prefix).
cmake_minimum_required(VERSION 3.20)
project(stylefill_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(stylefill CONFIG REQUIRED)
add_executable(coverage_of coverage_of.cpp)
target_link_libraries(coverage_of PRIVATE stylefill::stylefill)
