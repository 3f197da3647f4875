aniso_add_test(test_core SOURCES test_NeighbourGrid.cc test_StageTimer.cc test_CubicSpline.cc LIBS aniso_core)
