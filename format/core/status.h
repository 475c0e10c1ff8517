// Status, StatusOr and the SLF_* macros: the public vocabulary in include/slf/status.h (an
// installed header), here under the name every layer of format/ has always included.
#pragma once

#include "slf/status.h"
