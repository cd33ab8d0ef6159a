// The saliency model's options, shared by `saliency` and `render --mode selective`: channels,
// weights, opponency, tone-map exposure, noise floor, viewing set-up and every fall-off
// constant of saliency::Options.
#pragma once

#include <span>

#include "app/cli.h"
#include "saliency/saliency.h"
#include "selective/allocation.h"

namespace sel::app {

std::span<const OptionSpec> saliency_model_option_specs();

// Options{} with the command line's changes. fps is left 0 unless --fps is given (the caller
// puts the scene's). UsageError names the option for bad values, unknown channels, a weight
// on a channel --channels leaves out, or every weight 0.
saliency::Options parse_saliency_model_options(const ParsedArgs& args);

// --curve linear|sqrt (render's and bench's allocation curve); linear when not given.
selective::AllocationOptions::Curve parse_curve_option(const ParsedArgs& args);

}  // namespace sel::app
