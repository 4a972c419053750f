"""The vehicle: parameters (Table 1), rigid-body dynamics (1)-(11), rotors (7)-(10), sensors."""
