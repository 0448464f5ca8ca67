// The dtof executable: the tool of dtof::tool::run with the built-in layouts.
#include "commands.hpp"

int main(int argc, char** argv) {
    return dtof::tool::run(argc, argv);
}
