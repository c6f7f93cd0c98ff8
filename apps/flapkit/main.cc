#include "flapkit/app.h"

int main(int argc, char** argv) { return flapkit::Main(argc, argv); }
