# Tests of live gain swaps (issue 5): the designer's swap checks (unit) and the stage / commit /
# abort protocol with real processes over real DDS (integration). Paths relative to tests/.
set(_sw ${CMAKE_CURRENT_LIST_DIR})

jointnet_unit_test(NAME designer_swap_test SOURCES ${_sw}/unit/designer_swap_test.cpp
                   LIBS jointnet::designer)
