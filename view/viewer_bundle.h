// cablepath view: the viewer script (view/web/viewer.js with three.js), bundled at build time into
// a generated source file (view/embed_bundle.cmake). Empty when npm was missing at build time.
#pragma once

namespace cablepath {

extern const char* const kViewerBundle;
extern const bool kViewerBundleBuilt;

}  // namespace cablepath
