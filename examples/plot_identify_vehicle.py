"""
Identify your car from its own drive
====================================

A car whose springs, dampers, tyres and wheel masses are up to 25 % off the paper's, carrying a
30 % payload, drives 60 s over a class C road (200 Hz, 20 dB). Starting from the paper's car,
:func:`roadss.identify.identification.identify_vehicle` finds the payload, the wheel masses and the
spring, damper and tyre rates by maximum likelihood, with standard errors. What
``roadss identify sensors.csv --speed 20 --out car.toml`` does on the command line.

The left panel is the likelihood over two of the parameters, the payload and the front spring
rate, the others held at their estimates, around the estimate (the cross), with the 1- and
2-standard-error ellipses that the Fisher information gives for that pair alone (its 2 x 2
block); the reported standard errors are wider, since they let every other parameter move too.
The right panel is why one parameter must be held: scaling every mass, spring and damper of the
car together leaves the likelihood flat, while the payload alone is sharply identified.
"""

import matplotlib.pyplot as plt
import numpy as np

import roadss
from roadss.core.metrics import band_limit, mac
from roadss.estimate import KalmanRoadEstimator
from roadss.identify import identify_vehicle, log_likelihood, scaled_vehicle
from roadss.io.sensors import observation_set
from roadss.vehicle import vehicle_template

prior = vehicle_template("full")
off = {
    "mu_front": 1.1,
    "mu_rear": 0.85,
    "ks_front": 1.2,
    "ks_rear": 0.8,
    "cs_front": 1.25,
    "cs_rear": 0.8,
    "kt_front": 1.1,
    "kt_rear": 0.9,
    "payload": 1.3,
}
truth = scaled_vehicle(prior, off)
fs, speed = 200.0, 20.0
drive = roadss.simulate_drive(truth, "C", seed=3, speed=speed, duration=60.0, fs=fs, snr_db=20.0)
obs = observation_set(drive.sensors, "full")
found = identify_vehicle(obs, speed, free="all")
print(f"{found.iterations} iterations, converged: {found.converged}")

# %%
# The identified car is the true one divided by the front wheel mass's error (held at the
# prior's 53 kg, the true one is 58.3 kg): every ratio is identified, not the scale.
scale = found.vehicle.params().mu_front / truth.params().mu_front
print(f"{'parameter':10} {'truth x scale':>14} {'identified':>12} {'std error':>10}")
for p in found.parameters[:-1]:
    true = off["payload"] if p.name == "payload" else getattr(truth.params(), p.name)
    print(f"{p.name:10} {true * scale:14.5g} {p.value:12.5g} {p.standard_error:10.2g}")

# %%
# The road with the paper's car and with the identified one (band MAC, wavelengths 1-50 m).


def band_mac(estimate):
    return [
        mac(band_limit(e, fs, speed), band_limit(r, fs, speed))
        for e, r in zip(estimate.road_, drive.roads)
    ]


for label, car in (("paper's car", prior), ("identified", found.vehicle), ("true car", truth)):
    macs = band_mac(KalmanRoadEstimator("full", vehicle=car).fit(obs, speed))
    print(f"{label:12} " + "  ".join(f"{m:.4f}" for m in macs))

# %%
# The likelihood surface of the payload and the front spring rate, the other parameters at
# their estimates, and the likelihood along the common scale of the whole car.
values = {p.name: p for p in found.parameters}
pay, ks = values["payload"], values["ks_front"]
i, j = found.parameters.index(pay), found.parameters.index(ks)
pair = np.linalg.inv(np.linalg.inv(found.covariance)[np.ix_([i, j], [i, j])])  # log units
se_pay, se_ks = np.sqrt(np.diag(pair)) * [pay.value, ks.value]
rho = pair[0, 1] / np.sqrt(pair[0, 0] * pair[1, 1])
dx = np.linspace(-3, 3, 13)
surface = np.array(
    [
        [
            log_likelihood(
                obs,
                speed,
                scaled_vehicle(
                    found.vehicle,
                    {
                        "payload": 1 + a * se_pay / pay.value,
                        "ks_front": 1 + b * se_ks / ks.value,
                    },
                ),
                found.gd_n0,
            )
            for a in dx
        ]
        for b in dx
    ]
)
surface -= surface.max()

fields = [n for n in prior.values if n not in ("a1", "a2", "b1", "b2")]
factors = np.linspace(0.9, 1.1, 41)
along_scale = [
    log_likelihood(obs, speed, scaled_vehicle(found.vehicle, {n: f for n in fields}), found.gd_n0)
    for f in factors
]
along_payload = [
    log_likelihood(obs, speed, scaled_vehicle(found.vehicle, {"payload": f}), found.gd_n0)
    for f in factors
]

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
P, K = pay.value + dx * se_pay, ks.value + dx * se_ks
cs = ax1.contourf(P, K / 1e3, surface, levels=np.linspace(-6, 0, 13), cmap="viridis", extend="min")
fig.colorbar(cs, ax=ax1, label="log-likelihood - maximum [nats]")
t = np.linspace(0, 2 * np.pi, 200)
for r in (1, 2):  # the Fisher information's ellipses, r standard errors
    u, v = r * np.cos(t), r * (rho * np.cos(t) + np.sqrt(1 - rho**2) * np.sin(t))
    ax1.plot(pay.value + u * se_pay, (ks.value + v * se_ks) / 1e3, "w--")
ax1.plot(pay.value, ks.value / 1e3, "w+", ms=14, mew=2)
ax1.set(
    xlabel="payload factor",
    ylabel="ks_front [kN/m]",
    title=f"two parameters, correlation {rho:+.2f}",
)
ax2.plot(factors, np.array(along_scale) - max(along_payload), label="the whole car scaled")
ax2.plot(factors, np.array(along_payload) - max(along_payload), label="the payload alone")
ax2.set(
    xlabel="factor on the identified car",
    ylabel="log-likelihood - maximum [nats]",
    ylim=(-400, 20),
    title="what a drive can tell",
)
ax2.legend()
fig.tight_layout()
plt.show()
