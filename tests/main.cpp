// The one Catch2 main of raylanes_tests.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
