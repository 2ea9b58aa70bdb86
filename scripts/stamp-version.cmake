# Writes OUT (stylefill/generated/version.hpp) from IN (lib/version.hpp.in) with the
# git commit of SRC, plus "-dirty" when the working tree differs from it (a tracked
# file changed, or an untracked file that git does not ignore); "unknown" outside a
# checkout. Run at every build (target stylefill_version); OUT is rewritten only when
# the text changes, so an unchanged stamp recompiles nothing.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE STYLEFILL_GIT_COMMIT
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT STYLEFILL_GIT_COMMIT)
  set(STYLEFILL_GIT_COMMIT "unknown")
else()
  # --no-optional-locks: a build must not take git's index lock.
  execute_process(COMMAND git --no-optional-locks status --porcelain
    WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE changes ERROR_QUIET RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0 OR NOT changes STREQUAL "")
    string(APPEND STYLEFILL_GIT_COMMIT "-dirty")
  endif()
endif()
configure_file(${IN} ${OUT}.tmp @ONLY)
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
