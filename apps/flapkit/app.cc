#include "flapkit/app.h"
int flapkit::Main(int, char**) { return 0; }
