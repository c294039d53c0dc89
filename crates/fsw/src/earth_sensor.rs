//! TODO(earth_sensor): conical-scan chord processing (being written).
