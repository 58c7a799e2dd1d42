"""Quickstart: a two-suspension Model II car on random roughness (run in CI)."""

import guideway as gw

design = gw.SuspensionDesign(
    model=gw.SuspensionModel.II, f_s_hz=0.75, f_u_hz=1.0, zeta_s=0.1, mass_ratio=0.25
)
car = gw.Car.with_equal_shares(
    design=design,
    sprung_mass=40_380.0,  # kg
    positions_m=[10.0, -10.0],  # from the c.g., front first
    pitch_inertia=36.0 * 40_380.0,  # kg m^2
)
response = gw.RandomResponseSolver(band_hz=(0.1, 80.0)).solve(
    car, speed_m_per_s=125.0, roughness=gw.NMI92_ROUGHNESS
)
g = gw.NMI92_STANDARD_GRAVITY
for location in ("front", "center", "rear"):
    acc = float(gw.select_location(response.rms, "acceleration", location)) / g
    print(f"{location:>6}: RMS acceleration {acc:.4f} g")
print("RMS gap front/rear [m]:", response.rms.gap.values.round(5))
print(gw.modal_analysis(car)[["natural_frequency_hz", "damping_ratio", "pitch_participation"]])
