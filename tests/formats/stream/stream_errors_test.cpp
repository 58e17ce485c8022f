// open_volume_stream on bad input: truncated files in every format, gzip cut in the middle, bad
// ranges, missing fields, encodings that cannot be streamed.
#include <gtest/gtest.h>
#include "stream_test_util.hpp"
