#pragma once
// Builders of the realistic presets (see presets.h).

#include "fungraph/synth/furniture.h"

namespace fungraph::synth {

void BuildKitchen(FurnitureKit& kit);
void BuildBedroom(FurnitureKit& kit);
void BuildBathroom(FurnitureKit& kit);
void BuildOffice(FurnitureKit& kit);

}  // namespace fungraph::synth
