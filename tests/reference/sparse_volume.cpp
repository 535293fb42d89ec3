#include "tests/reference/sparse_volume.h"
