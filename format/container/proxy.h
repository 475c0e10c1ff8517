// Where a depth proxy came from (spec/slf.md section 11, the `prxy` chunk's origin byte).
#pragma once

// ProxyOrigin, kMaxProxyOrigin and proxy_origin_name are public: include/slf/types.h.
#include "slf/types.h"
