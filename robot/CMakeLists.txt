# robot: URDF robots (urdfdom), meshes (assimp), forward and inverse kinematics, motions Theta(t).
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
cablepath_module(robot robot_model.cpp urdf_loader.cpp mesh.cpp kinematics.cpp motion.cpp)
# TinyXML (the XML parser urdfdom uses) reads the URDF a second time to find what urdfdom dropped.
find_library(CABLEPATH_TINYXML_LIBRARY tinyxml REQUIRED)
target_link_libraries(cablepath_robot PUBLIC cablepath::engine PRIVATE ${urdfdom_LIBRARIES} assimp::assimp
  ${CABLEPATH_TINYXML_LIBRARY})
target_include_directories(cablepath_robot PRIVATE ${urdfdom_INCLUDE_DIRS})
