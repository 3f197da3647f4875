# OpenVDB installs no package config, only its find module FindOpenVDB.cmake: Debian 12 in
# /usr/lib/<multiarch>/cmake/OpenVDB, an upstream build in <prefix>/lib/cmake/OpenVDB (docs/build.md,
# pitfall 2). This finds that folder under the usual prefixes (or OpenVDB_ROOT, or the cache
# variable OpenVDB_MODULE_DIR) and puts it on CMAKE_MODULE_PATH, so that find_package(OpenVDB)
# works on any multiarch triplet. Used by the build and by the installed package config.
if(NOT OpenVDB_MODULE_DIR)
  find_path(OpenVDB_MODULE_DIR FindOpenVDB.cmake
    HINTS ${OpenVDB_ROOT} ENV OpenVDB_ROOT
    PATHS ${CMAKE_PREFIX_PATH} ${CMAKE_SYSTEM_PREFIX_PATH}
    PATH_SUFFIXES lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB lib64/cmake/OpenVDB
    DOC "Folder of OpenVDB's FindOpenVDB.cmake"
    NO_DEFAULT_PATH)
endif()
if(OpenVDB_MODULE_DIR)
  list(APPEND CMAKE_MODULE_PATH ${OpenVDB_MODULE_DIR})
endif()
