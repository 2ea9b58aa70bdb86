# Writes OUT (stylefill/generated/version.hpp) from IN (lib/version.hpp.in) with the
# git commit of SRC, plus "-dirty" when the working tree differs from it (a tracked
# file changed, or an untracked file that git does not ignore); "unknown" outside a
# checkout; and STYLEFILL_SOURCE_STATE (below). Run at every build (target stylefill_version); OUT is rewritten only when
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
# The source state: the commit, and for a dirty tree a digest of its differences
# (tracked changes and the untracked files' names and contents), so two builds of
# different dirty trees are told apart (the analysis cache keys on it).
set(STYLEFILL_SOURCE_STATE "${STYLEFILL_GIT_COMMIT}")
if(STYLEFILL_GIT_COMMIT MATCHES "-dirty$")
  # A build folder inside the tree that git does not ignore is left out: its files
  # (this header among them) change at every build.
  set(exclude "")
  if(BIN)
    file(RELATIVE_PATH rel "${SRC}" "${BIN}")
    if(NOT rel MATCHES "^\\.\\." AND NOT rel STREQUAL "")
      set(exclude ":(exclude)${rel}")
    endif()
  endif()
  execute_process(COMMAND git --no-optional-locks diff HEAD --binary --no-ext-diff --no-textconv
    WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE diff ERROR_QUIET)
  execute_process(COMMAND git --no-optional-locks ls-files --others --exclude-standard -- . ${exclude}
    WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE untracked ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(state "${diff}")
  if(NOT untracked STREQUAL "")
    string(REPLACE "\n" ";" untracked "${untracked}")
    foreach(f IN LISTS untracked)
      if(EXISTS "${SRC}/${f}" AND NOT IS_DIRECTORY "${SRC}/${f}")
        file(SHA256 "${SRC}/${f}" h)
        string(APPEND state "${f} ${h}\n")
      endif()
    endforeach()
  endif()
  string(SHA256 digest "${state}")
  string(SUBSTRING "${digest}" 0 16 digest)
  string(APPEND STYLEFILL_SOURCE_STATE "-${digest}")
endif()
configure_file(${IN} ${OUT}.tmp @ONLY)
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
if(IN2)
  configure_file(${IN2} ${OUT2}.tmp @ONLY)
  file(COPY_FILE ${OUT2}.tmp ${OUT2} ONLY_IF_DIFFERENT)
endif()
