# cable: cable properties, segments between guides, metrics (Conditions 1-3), the cantilever
# experiment and its elastica reference. Links engine only.
cablepath_module(cable properties.cpp cable.cpp elastica.cpp cantilever.cpp)
target_link_libraries(cablepath_cable PUBLIC cablepath::engine)
# Square roots over arrays as vector instructions (the initial curve's arc length); the values are
# the same, only errno is not set.
target_compile_options(cablepath_cable PRIVATE -fno-math-errno)
install(TARGETS cablepath_cable EXPORT cablepathTargets)
install(FILES properties.h cable.h elastica.h cantilever.h
  DESTINATION ${CABLEPATH_INSTALL_INCLUDE}/cable)
