cmake_minimum_required(VERSION 3.20)
project(stylefill VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(STYLEFILL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(STYLEFILL_TSAN "Build with ThreadSanitizer (clang, LLVM libomp; run with Archer)" OFF)
option(STYLEFILL_FUZZ "Build the library and the libFuzzer targets only (clang, ASan+UBSan)" OFF)
option(STYLEFILL_BENCHES "Build the benchmark executables" ON)
if(STYLEFILL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if((STYLEFILL_TSAN OR STYLEFILL_FUZZ) AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "STYLEFILL_TSAN and STYLEFILL_FUZZ need clang++ (configure with -DCMAKE_CXX_COMPILER=clang++)")
endif()
if(STYLEFILL_TSAN)
  # clang's FindOpenMP flags are -fopenmp=libomp: LLVM's runtime, which Archer
  # (OMP_TOOL_LIBRARIES=libarcher.so) teaches TSan about barriers and tasks.
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(STYLEFILL_FUZZ)
  # The library gets coverage instrumentation; only the fuzz targets link libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(SLEEF REQUIRED IMPORTED_TARGET sleef)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(doctest REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)


# Schemas are embedded into the library so the binary needs no data files.
set(GEN_DIR ${CMAKE_BINARY_DIR}/generated)
# So are the report page's HTML, CSS and JavaScript (lib/src/report/assets).
function(stylefill_embed dir header namespace)
  file(GLOB files CONFIGURE_DEPENDS ${dir}/*)
  add_custom_command(
    OUTPUT ${GEN_DIR}/stylefill/generated/${header}
    COMMAND ${CMAKE_COMMAND} -DOUT=${GEN_DIR}/stylefill/generated/${header}
            -DDIR=${dir} -DNAMESPACE=${namespace} -P ${CMAKE_SOURCE_DIR}/scripts/embed-files.cmake
    DEPENDS ${files} ${CMAKE_SOURCE_DIR}/scripts/embed-files.cmake
    COMMENT "Embedding ${dir}")
endfunction()
stylefill_embed(${CMAKE_SOURCE_DIR}/schemas schemas.hpp stylefill::schemas)
stylefill_embed(${CMAKE_SOURCE_DIR}/lib/src/report/assets report_assets.hpp stylefill::report_assets)
# The git commit goes into provenance, manifests and --version: stamped at every build
# (not at configure time), with "-dirty" when the tree differs from the commit;
# version.hpp changes, and its includers recompile, only when the stamp does.
add_custom_target(stylefill_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DIN=${CMAKE_SOURCE_DIR}/lib/version.hpp.in
          -DOUT=${GEN_DIR}/stylefill/generated/version.hpp -DPROJECT_VERSION=${PROJECT_VERSION}
          -DIN2=${CMAKE_SOURCE_DIR}/lib/source_state.hpp.in -DOUT2=${GEN_DIR}/stylefill/generated/source_state.hpp
          -DBIN=${CMAKE_BINARY_DIR}
          -P ${CMAKE_SOURCE_DIR}/scripts/stamp-version.cmake
  BYPRODUCTS ${GEN_DIR}/stylefill/generated/version.hpp ${GEN_DIR}/stylefill/generated/source_state.hpp
  COMMENT "Stamping the git commit")

include(GNUInstallDirs)
file(GLOB_RECURSE LIB_SOURCES CONFIGURE_DEPENDS lib/src/*.cpp)
add_library(stylefill_lib STATIC ${LIB_SOURCES} ${GEN_DIR}/stylefill/generated/schemas.hpp
  ${GEN_DIR}/stylefill/generated/report_assets.hpp)
target_include_directories(stylefill_lib PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/lib/include>
  $<BUILD_INTERFACE:${GEN_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
add_dependencies(stylefill_lib stylefill_version)
target_compile_options(stylefill_lib PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(stylefill_lib PUBLIC EIGEN_DONT_PARALLELIZE)
# Same bits on every x86-64 CPU (README, Determinism): never contract a*b+c into an FMA,
# and never -march (the baseline x86-64 the compiler targets has no FMA or AVX; meta_test
# checks the binary for them). Transcendentals come from SLEEF (base/dmath.hpp).
target_compile_options(stylefill_lib PUBLIC -ffp-contract=off)
target_link_libraries(stylefill_lib PUBLIC Eigen3::Eigen PkgConfig::SLEEF SQLite::SQLite3
  nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX OpenSSL::Crypto Threads::Threads ZLIB::ZLIB)

# Fuzz targets (tests/fuzz/fuzz_NAME.cpp). STYLEFILL_FUZZ builds them as libFuzzer
# executables (scripts/fuzz.sh runs them); every other build links each with a small
# main as replay_NAME, and ctest replays the seeds and tests/fuzz-regressions/NAME.
file(GLOB FUZZ_SOURCES CONFIGURE_DEPENDS tests/fuzz/fuzz_*.cpp)
if(STYLEFILL_FUZZ)
  foreach(src ${FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer -Wall -Wextra -Wpedantic)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE stylefill_lib)
  endforeach()
  return()  # no CLI, tests or benchmarks in the fuzz build
endif()

file(GLOB CMD_SOURCES CONFIGURE_DEPENDS cmd/*.cpp)
add_executable(stylefill ${CMD_SOURCES})
target_compile_options(stylefill PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(stylefill PRIVATE stylefill_lib CLI11::CLI11)

enable_testing()
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
add_executable(stylefill_tests ${TEST_SOURCES})
# main.cpp compiles doctest's implementation; in a unity build (preset asan) another
# file's doctest.h include would come first and leave it out.
set_source_files_properties(tests/main.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_link_libraries(stylefill_tests PRIVATE stylefill_lib doctest::doctest)
target_compile_definitions(stylefill_tests PRIVATE
  STYLEFILL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  STYLEFILL_BUILD_DIR="${CMAKE_BINARY_DIR}"
  STYLEFILL_BINARY="$<TARGET_FILE:stylefill>")
add_dependencies(stylefill_tests stylefill)
include(doctest)
doctest_discover_tests(stylefill_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  PROPERTIES SKIP_REGULAR_EXPRESSION "\\[skipped\\]")

foreach(src ${FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" target ${name})
  add_executable(replay_${target} ${src} tests/fuzz/replay_main.cpp)
  target_compile_options(replay_${target} PRIVATE -Wall -Wextra -Wpedantic)
  target_link_libraries(replay_${target} PRIVATE stylefill_lib)
  add_test(NAME fuzz-replay-${target}
    COMMAND replay_${target} ${CMAKE_SOURCE_DIR}/tests/fuzz/seeds/${target}
            ${CMAKE_SOURCE_DIR}/tests/fuzz-regressions/${target})
  # A regression that is a timeout fails here too (the seeds replay in well under a second).
  set_tests_properties(fuzz-replay-${target} PROPERTIES LABELS fuzz TIMEOUT 30)
endforeach()

if(STYLEFILL_BENCHES)
  file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS tests/bench/*.cpp)
  foreach(src ${BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(bench_${name} ${src})
    target_link_libraries(bench_${name} PRIVATE stylefill_lib)
  endforeach()
endif()

# The Python module `stylefill` (lib/python/module.cpp, pybind11 from Debian's
# pybind11-dev): a corpus read-only, clips as NumPy arrays. Built for Debian's python3
# unless -DPython_EXECUTABLE says otherwise, into build/python, and installed into
# lib/python3/dist-packages (Debian's folder for modules of every python3 version).
# Sanitizer builds leave it out (an ASan library cannot be loaded into python3).
option(STYLEFILL_PYTHON "Build the Python module (needs pybind11-dev)" ON)
if(STYLEFILL_PYTHON AND NOT STYLEFILL_SANITIZE AND NOT STYLEFILL_TSAN)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.10 CONFIG)
  if(pybind11_FOUND)
    set_target_properties(stylefill_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
    pybind11_add_module(stylefill_python MODULE NO_EXTRAS lib/python/module.cpp)
    set_target_properties(stylefill_python PROPERTIES OUTPUT_NAME stylefill
      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
    target_compile_options(stylefill_python PRIVATE -Wall -Wextra)
    target_link_libraries(stylefill_python PRIVATE stylefill_lib)
    add_dependencies(stylefill_tests stylefill_python)
    set(STYLEFILL_PYTHON_DIR lib/python3/dist-packages CACHE STRING "Where the Python module installs, below the prefix")
    install(TARGETS stylefill_python LIBRARY DESTINATION ${STYLEFILL_PYTHON_DIR})
  else()
    message(STATUS "pybind11 not found: the Python module is not built (apt-get install pybind11-dev)")
  endif()
endif()

# The report page in headless Chromium (tests/browser/report_e2e.py, WebDriver over
# HTTP, standard library only). Exit 77 = skipped where Chromium is absent, unless
# STYLEFILL_REQUIRE_BROWSER=1 (set by .ci/run).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME report_browser_e2e
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tests/browser/report_e2e.py
            --stylefill $<TARGET_FILE:stylefill> --workdir ${CMAKE_BINARY_DIR}/browser-e2e)
  set_tests_properties(report_browser_e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# Install (README, Install): the binary; the static library libstylefill.a, its headers
# and a CMake package (find_package(stylefill CONFIG), target stylefill::stylefill, its
# dependencies found by the package); a pkg-config file; the schemas; the man page
# (help2man, from every subcommand's --help) and bash completion. `make package`
# (CPack) makes stylefill_VERSION_amd64.deb of the same files under /usr.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# Installing builds nothing (make install and make package build first): CPack's
# preinstall step must not relink the binary under a running test suite.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
set_target_properties(stylefill_lib PROPERTIES OUTPUT_NAME stylefill EXPORT_NAME stylefill)
install(TARGETS stylefill RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS stylefill_lib EXPORT stylefillTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY lib/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(STYLEFILL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/stylefill)
install(EXPORT stylefillTargets NAMESPACE stylefill:: DESTINATION ${STYLEFILL_CMAKE_DIR})
configure_package_config_file(scripts/install/stylefillConfig.cmake.in ${CMAKE_BINARY_DIR}/stylefillConfig.cmake
  INSTALL_DESTINATION ${STYLEFILL_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/stylefillConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/stylefillConfig.cmake ${CMAKE_BINARY_DIR}/stylefillConfigVersion.cmake
  DESTINATION ${STYLEFILL_CMAKE_DIR})
# The .pc file finds its prefix from where it lies, so `cmake --install --prefix P` works.
file(RELATIVE_PATH STYLEFILL_PC_UP /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
configure_file(scripts/install/stylefill.pc.in ${CMAKE_BINARY_DIR}/stylefill.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/stylefill.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(DIRECTORY schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/stylefill/schemas)
install(FILES scripts/install/stylefill.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
  RENAME stylefill)
find_program(HELP2MAN help2man REQUIRED)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/stylefill.1.gz
  COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/install/man-include.sh $<TARGET_FILE:stylefill> ${CMAKE_BINARY_DIR}/man-include
  COMMAND ${HELP2MAN} --no-info --no-discard-stderr --version-string "stylefill ${PROJECT_VERSION}"
          --name "fill the missing action x style cells of a BVH corpus"
          --include ${CMAKE_BINARY_DIR}/man-include --output ${CMAKE_BINARY_DIR}/stylefill.1 $<TARGET_FILE:stylefill>
  COMMAND gzip -9nf ${CMAKE_BINARY_DIR}/stylefill.1
  DEPENDS stylefill ${CMAKE_SOURCE_DIR}/scripts/install/man-include.sh
  COMMENT "Writing the man page stylefill(1)")
add_custom_target(stylefill_man ALL DEPENDS ${CMAKE_BINARY_DIR}/stylefill.1.gz)
install(FILES ${CMAKE_BINARY_DIR}/stylefill.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME stylefill)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "fill the missing action x style cells of a BVH motion-capture corpus")
set(CPACK_PACKAGE_CONTACT "stylefill maintainers <stylefill@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)   # stylefill_VERSION_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)    # Depends from dpkg-shlibdeps on the binary
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# What the headers and the CMake package need to build against the library.
# The Python module is built for python3.11 and returns NumPy arrays.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3 (>= 3.11), python3 (<< 3.12), python3-numpy")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libeigen3-dev, libsqlite3-dev, libsleef-dev, nlohmann-json3-dev, libssl-dev, zlib1g-dev, pkg-config")
include(CPack)
