# TOM-B's gyro, accelerometers and navigation as they read, in raw counts: scale, offset, noise,
# drift, vibration and the converters' saturation (ch. 1.4.3, ch. 4.4).
flatfloor_library(flatfloor_plant_sensors
  SOURCES sensors.cpp
  DEPS Eigen3::Eigen)
