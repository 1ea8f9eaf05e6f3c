// liquepipe tests — Catch2 for test files that include dolfinx headers.
//
// dolfinx/common/log.h (pulled in by most dolfinx headers) includes loguru
// with LOGURU_REPLACE_GLOG, which redefines CHECK as loguru's CHECK_S: an
// assertion that aborts the process on failure and is never counted by
// Catch2. Including log.h first (it has an include guard) and Catch2 after
// it keeps Catch2's CHECK, which reports the values and carries on.
#pragma once

#include <dolfinx/common/log.h>
#undef CHECK
#include <catch2/catch.hpp>
