# The build enforces the dependency graph: each library's headers are visible only to the
# targets that link it (directly or through PUBLIC links), so a wrong include fails to build.
#
# hdc_include_root(<target> <name> [DIR <folder>] [PRIVATE]) gives <target> its own include
# root in the build tree, build/include/<target>/, holding one symbolic link <name> -> <folder>
# (default: the calling CMakeLists.txt's folder), and adds that root to <target>'s include
# path: PUBLIC (its consumers see it) for libraries, PRIVATE for programs. Sources keep their
# spellings ("io/dataset.h", "reports/table.h"): `#include "io/dataset.h"` resolves through
# build/include/hdc_io/io -> lib/io, and nowhere else. Neither lib/ nor the repository root is
# on any target's path (lib/model adds its own folder privately, for "engine/" and "kernels/").
function(hdc_include_root target name)
  cmake_parse_arguments(ARG "PRIVATE" "DIR" "" ${ARGN})
  if(NOT ARG_DIR)
    set(ARG_DIR ${CMAKE_CURRENT_SOURCE_DIR})
  endif()
  set(root ${CMAKE_BINARY_DIR}/include/${target})
  file(MAKE_DIRECTORY ${root})
  # A stale link (a moved source folder) is replaced; an existing correct one is kept.
  if(IS_SYMLINK ${root}/${name})
    file(READ_SYMLINK ${root}/${name} current)
    if(NOT current STREQUAL ARG_DIR)
      file(REMOVE ${root}/${name})
    endif()
  endif()
  if(NOT EXISTS ${root}/${name})
    file(CREATE_LINK ${ARG_DIR} ${root}/${name} SYMBOLIC)
  endif()
  if(ARG_PRIVATE)
    target_include_directories(${target} PRIVATE ${root})
  else()
    target_include_directories(${target} PUBLIC ${root})
  endif()
endfunction()
