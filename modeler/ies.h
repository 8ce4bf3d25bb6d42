// IES LM-63 photometric files (the formats of 1986, 1991, 1995 and 2002): a luminaire's
// candela table, read into an IntensityTable (schema/intensity_table.h).
//
// Read: the header line (IESNA:LM-63-2002, IESNA:LM-63-1995, IESNA91, or none for 1986), the
// [KEYWORD] lines (kept as text, not interpreted), TILT=NONE, then the numbers, which may be
// spread over lines at will: lamps, lumens per lamp (-1: absolute photometry), candela multiplier,
// vertical and horizontal angle counts, photometric type, units, width, length, height, ballast
// factor, the ballast-lamp factor (1995; "future use", 1, in 2002), input watts, the vertical
// angles, the horizontal angles, then the candela values plane by plane (each horizontal angle
// in turn, its vertical angles in order). Candela = value * multiplier * ballast factor *
// ballast-lamp factor.
//
// Supported: type C photometry (photometric type 1) with horizontal angles 0 (rotational
// symmetry), 0 to 90 (symmetry in each quadrant), 0 to 180 (bilateral about the C0-C180 plane)
// or 0 to 360 (none; a table ending before 360 wraps to its 0 plane), expanded to the full circle;
// vertical angles ascending within [0, 180] (the intensity is 0 beyond them). Refused, by a
// one-line error naming the file and the line: TILT=INCLUDE or a TILT file (tilt factors), types
// A and B, a horizontal range starting at 90, fewer numbers than the counts ask, a value that is
// not a number, negative candela, angles that do not ascend.
#pragma once

#include <memory>
#include <string>

#include "engine/status.h"
#include "schema/intensity_table.h"

namespace cellar {

struct IesPhotometry {
  std::string format;  // "LM-63-2002", "LM-63-1995", "LM-63-1991" or "LM-63-1986"
  std::string luminaire;  // the [LUMINAIRE] keyword's text, or ""
  int lamps = 0;
  double lumens_per_lamp = 0;  // -1: absolute photometry
  double input_watts = 0;
  // The table in absolute candela; its total() is the luminaire's flux in lumens.
  std::shared_ptr<const IntensityTable> table;
};

// Parses `text`, read from `name` (which errors name: "name:LINE: ..."). InvalidArgument.
Status ParseIes(const std::string& text, const std::string& name, IesPhotometry* out);

// Reads and parses the file at `path`: IOError "path: cannot read ..." when it cannot be read.
Status ReadIesFile(const std::string& path, IesPhotometry* out);

}  // namespace cellar
