#pragma once
/// \file default_suite.h
/// \brief Force-included first in every test file (see CMakeLists.txt): its test cases are in the
/// doctest suite `fast` unless a case says `* doctest::test_suite("slow")`. CTest labels each case
/// by its suite, so `ctest -L fast` and `ctest -L slow` split the suite.

#include <doctest/doctest.h>

TEST_SUITE_BEGIN("fast");
