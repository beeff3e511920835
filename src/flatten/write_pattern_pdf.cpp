// pattern.pdf through librsvg + cairo: each SVG page at its intrinsic size (mm → points at 72 dpi).

#include "cutflow/flatten/write_pattern_pdf.h"

#include "cutflow/core/errors.h"

#include <cstdio>

#ifdef CUTFLOW_HAS_RSVG
#include <cairo-pdf.h>
#include <cairo.h>
#include <librsvg/rsvg.h>
#endif

namespace cutflow {

#ifdef CUTFLOW_HAS_RSVG

bool pattern_pdf_available() { return true; }

void write_pattern_pdf(const std::string& pdf_path, const std::vector<std::string>& pages) {
  if (pages.empty()) throw IoError(pdf_path + ": no pattern pages");
  const std::string tmp = pdf_path + ".tmp";
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
  std::string failure;
  for (const std::string& page : pages) {
    GError* err = nullptr;
    RsvgHandle* svg = rsvg_handle_new_from_file(page.c_str(), &err);
    if (!svg) {
      failure = page + ": " + (err ? err->message : "cannot be read");
      if (err) g_error_free(err);
      break;
    }
    rsvg_handle_set_dpi(svg, 72.0);  // CSS units to PDF points
    double w = 0, h = 0;
    if (!rsvg_handle_get_intrinsic_size_in_pixels(svg, &w, &h) || !(w > 0 && h > 0)) {
      failure = page + ": no width and height";
      g_object_unref(svg);
      break;
    }
    if (!surface) {
      surface = cairo_pdf_surface_create(tmp.c_str(), w, h);
      cr = cairo_create(surface);
    } else {
      cairo_pdf_surface_set_size(surface, w, h);
    }
    const RsvgRectangle viewport = {0, 0, w, h};
    if (!rsvg_handle_render_document(svg, cr, &viewport, &err)) {
      failure = page + ": " + (err ? err->message : "cannot be rendered");
      if (err) g_error_free(err);
      g_object_unref(svg);
      break;
    }
    g_object_unref(svg);
    cairo_show_page(cr);
  }
  if (cr) cairo_destroy(cr);
  if (surface) {
    cairo_surface_finish(surface);
    if (failure.empty() && cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS)
      failure = std::string("cairo: ") + cairo_status_to_string(cairo_surface_status(surface));
    cairo_surface_destroy(surface);
  }
  if (!failure.empty()) {
    std::remove(tmp.c_str());
    throw IoError(pdf_path + ": " + failure);
  }
  if (std::rename(tmp.c_str(), pdf_path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw IoError(pdf_path + ": cannot be written");
  }
}

#else

bool pattern_pdf_available() { return false; }

void write_pattern_pdf(const std::string& pdf_path, const std::vector<std::string>&) {
  throw IoError(pdf_path + ": this cutflow was built without librsvg/cairo (no PDF)");
}

#endif

}  // namespace cutflow
