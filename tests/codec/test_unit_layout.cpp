#include "format/codec/haar.h"

#include <gtest/gtest.h>

#include "format/codec/unit_codec.h"

namespace slf {
namespace {
TEST(Haar, Placeholder) { SUCCEED(); }
}  // namespace
}  // namespace slf
