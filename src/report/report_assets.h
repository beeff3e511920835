#pragma once
// report.html's assets as text, compiled in by cmake/vendor_three_js.cmake (generated source).

#include <string>

namespace cutflow::report_assets {

std::string three_js();           ///< three.js's build/three.min.js; "" when built without it
std::string orbit_controls_js();  ///< three.js's examples/js/controls/OrbitControls.js, or ""
std::string three_license();      ///< three.js's LICENSE, or ""
std::string three_version();      ///< the version cmake/three_js.lock pins
std::string viewer_js();          ///< src/report/report_viewer.js
std::string report_css();         ///< src/report/report.css

}  // namespace cutflow::report_assets
