# config/plant.toml: the plant's body, effects, floor, sensors and nodes through a field table.
flatfloor_library(flatfloor_plant_settings
  SOURCES settings.cpp
  DEPS flatfloor_plant_dynamics flatfloor_plant_sensors flatfloor_config)
target_link_libraries(flatfloor_plant_settings PRIVATE fmt::fmt)
