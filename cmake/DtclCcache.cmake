# Compile through ccache when available. PCH needs the sloppiness settings
# below or ccache refuses to cache translation units that use the PCH;
# BASEDIR makes paths relative so clones in other folders share the cache.
if(DTCL_USE_CCACHE)
  find_program(DTCL_CCACHE_PROGRAM ccache)
  if(DTCL_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER
        ${CMAKE_COMMAND} -E env
        CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
        CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}
        CCACHE_NOHASHDIR=1
        CCACHE_MAXSIZE=8G
        ${DTCL_CCACHE_PROGRAM})
    set(CMAKE_C_COMPILER_LAUNCHER ${CMAKE_CXX_COMPILER_LAUNCHER})
    message(STATUS "dtcl: compiling through ccache (${DTCL_CCACHE_PROGRAM})")
  endif()
endif()
