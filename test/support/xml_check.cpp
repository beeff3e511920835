#include "support/xml_check.h"

#include <boost/property_tree/ptree.hpp>
#include <boost/property_tree/xml_parser.hpp>

namespace cutflow::test {

std::string xml_error(const std::string& path) {
  namespace pt = boost::property_tree;
  try {
    pt::ptree tree;
    pt::read_xml(path, tree, pt::xml_parser::no_comments);
    // The tree's children are the document's top-level elements (declaration and comments are
    // not elements); SVG needs exactly one root.
    int roots = 0;
    for (const auto& child : tree)
      if (child.first != "<xmlcomment>") ++roots;
    if (roots != 1) return path + ": " + std::to_string(roots) + " root elements";
    return "";
  } catch (const pt::xml_parser_error& e) {
    return e.what();
  }
}

}  // namespace cutflow::test
