aniso_add_test(test_core SOURCES test_NeighbourGrid.cc LIBS aniso_core)
