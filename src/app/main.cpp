// raylanes: the executable's entry point.
#include <string>
#include <vector>

#include "app/cli.h"

int main(int argc, char** argv) {
    return rt::app::run(std::vector<std::string>(argv + 1, argv + argc));
}
