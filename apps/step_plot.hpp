#pragma once
// The picture of a wheel's step response that `touchline pid step` writes: speed and set
// point above, the motor's duty below, against time from the step, as an SVG file any
// browser shows.

#include <string>

#include "touchline/control/step_test.hpp"

namespace touchline::apps {

std::string step_plot_svg(const control::StepTrace& trace, const std::string& title);

}  // namespace touchline::apps
