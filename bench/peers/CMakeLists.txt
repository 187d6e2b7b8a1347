# cablepath_peers: the same cable in cablepath, MuJoCo and Bullet (README.md). Built only when
# the peers are installed (`CABLEPATH_PEERS=1 scripts/setup` installs libmujoco-dev and
# libbullet-dev). Only this executable links them; the cablepath libraries never do.
# MuJoCo by library and header (Debian 12's mujocoConfig.cmake names a qhull include directory
# that its packages do not install).
find_library(CABLEPATH_MUJOCO_LIB mujoco)
find_path(CABLEPATH_MUJOCO_INCLUDE mujoco/mujoco.h)
if(CABLEPATH_MUJOCO_LIB AND CABLEPATH_MUJOCO_INCLUDE)
  add_library(cablepath_peers_mujoco UNKNOWN IMPORTED)
  set_target_properties(cablepath_peers_mujoco PROPERTIES IMPORTED_LOCATION ${CABLEPATH_MUJOCO_LIB}
    INTERFACE_INCLUDE_DIRECTORIES ${CABLEPATH_MUJOCO_INCLUDE})
endif()
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  # Double precision, as cablepath (Debian ships both builds).
  pkg_check_modules(CABLEPATH_BULLET QUIET IMPORTED_TARGET bullet-float64)
endif()

if(NOT TARGET cablepath_peers_mujoco OR NOT CABLEPATH_BULLET_FOUND)
  message(STATUS "bench/peers skipped: needs MuJoCo (libmujoco-dev) and Bullet (libbullet-dev, "
                 "bullet-float64); install them with CABLEPATH_PEERS=1 scripts/setup")
  return()
endif()

add_executable(cablepath_peers main.cpp scene.cpp engine_cablepath.cpp engine_mujoco.cpp
  engine_bullet.cpp)
target_link_libraries(cablepath_peers PRIVATE cablepath::cable cablepath_peers_mujoco
  PkgConfig::CABLEPATH_BULLET)
target_compile_definitions(cablepath_peers PRIVATE CABLEPATH_PEERS_MUJOCO CABLEPATH_PEERS_BULLET)
