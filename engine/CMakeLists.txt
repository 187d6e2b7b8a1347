# engine: the rigid-body chain and its XPBD solver. Links Eigen only.
cablepath_module(engine chain.cpp solver.cpp equilibrium.cpp settle.cpp)
target_link_libraries(cablepath_engine PUBLIC Eigen3::Eigen)
# sqrt without errno: the joint solve's core takes the vector square root (engine/lanes.h).
# -Wno-psabi: GCC notes that a four-double Pack is passed differently by code built for AVX; every
# helper taking one is always inlined into the core it serves (engine/lanes.h), so no such call is
# made, but the note comes at the end of the file, where the templates are instantiated.
target_compile_options(cablepath_engine PRIVATE -fno-math-errno -Wno-psabi)
install(TARGETS cablepath_engine EXPORT cablepathTargets)
# The API only: scratch.h, stages.h and cholesky6.h are the solver's inside and stay out.
install(FILES math.h chain.h contact.h solver.h equilibrium.h settle.h
  DESTINATION ${CABLEPATH_INSTALL_INCLUDE}/engine)
