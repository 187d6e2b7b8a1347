# engine: the rigid-body chain and its XPBD solver. Links Eigen only.
cablepath_module(engine chain.cpp solver.cpp equilibrium.cpp)
target_link_libraries(cablepath_engine PUBLIC Eigen3::Eigen)
install(TARGETS cablepath_engine EXPORT cablepathTargets)
install(FILES math.h chain.h solver.h equilibrium.h cholesky6.h DESTINATION ${CABLEPATH_INSTALL_INCLUDE}/engine)
