#pragma once
// The layout kept between runs in ConfigFilePath("layout.ini"): one "key = value" a line (left_width,
// bottom_height, group, align_tab, project_tab, bottom_tab, film_strip, plots). Unknown keys and malformed values
// are ignored (the default stays), so an old or hand-edited file never stops the workstation.
#include <string>

#include "core/status.h"
#include "ui/layout.h"

namespace twinlabel::ui {

std::string FormatLayoutSettings(const LayoutState& layout);
// Applies the keys found in `text` to `layout` (and selects the tabs it names at the next draw).
void ParseLayoutSettings(const std::string& text, LayoutState& layout);
// Reads the file into `layout`; a missing file leaves it as it is.
void LoadLayoutSettings(LayoutState& layout);
Status SaveLayoutSettings(const LayoutState& layout);

}  // namespace twinlabel::ui
