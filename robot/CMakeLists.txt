# robot: URDF robots (urdfdom), meshes (assimp), forward and inverse kinematics, motions Theta(t).
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
cablepath_module(robot robot_model.cpp urdf_loader.cpp mesh.cpp kinematics.cpp motion.cpp)
target_link_libraries(cablepath_robot PUBLIC cablepath::engine PRIVATE ${urdfdom_LIBRARIES} assimp::assimp)
target_include_directories(cablepath_robot PRIVATE ${urdfdom_INCLUDE_DIRS})
