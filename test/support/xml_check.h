#pragma once
/// \file xml_check.h
/// \brief Well-formedness of XML outputs (SVG), checked in C++ with Boost.PropertyTree's parser,
/// so the tests need nothing the setup script does not install.

#include <string>

namespace cutflow::test {

/// "" when the file parses as well-formed XML with a single root element; otherwise the parser's
/// message (file, line and defect).
std::string xml_error(const std::string& path);

}  // namespace cutflow::test
