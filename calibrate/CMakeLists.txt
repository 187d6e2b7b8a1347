# calibrate: the paper's Appendix identification (kappa_theta from the sag of a clamped cable,
# kappa_phi from a twist test) and Sec. 4's validation by markers on the cable
# (docs/CALIBRATION.md). Links cable only.
cablepath_module(calibrate table.cpp sag.cpp twist.cpp markers.cpp)
target_link_libraries(cablepath_calibrate PUBLIC cablepath::cable)
