"""docs/img/velocity-nan-burst.png: one 50 ms NaN burst on cylinder 1's
velocity (scenarios/faults/velocity-nan-bursts.json), diarc-tuned with and
without the sensor-fault guard: true and measured velocity, guard mode,
valve command, synchronization error. Run from the repository root with the
package installed: python docs/img/velocity-nan-burst.py"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import pneu  # noqa: E402

sc = pneu.Scenario.from_file("scenarios/faults/velocity-nan-bursts.json")
bare = pneu.simulate(sc, controller="diarc-tuned")
res = pneu.simulate(sc, controller="diarc-tuned", guard="on")
k = (res.t >= 7.4) & (res.t < 7.8)
t = res.t[k]
fig, ax = plt.subplots(4, 1, sharex=True, figsize=(7, 7))
ax[0].plot(t, res.xdot[k, 0], label="true xdot1")
ax[0].plot(t, res.xdot_measured[k, 0], ".", ms=2, label="measured xdot1 (NaN in the burst)")
ax[0].set_ylabel("m/s")
ax[0].legend(fontsize=7)
ax[1].step(t, res.guard_mode[k], where="post")
ax[1].set_ylabel("guard mode")
ax[1].set_yticks([0, 1, 2, 3])
ax[1].set_yticklabels(["normal", "degraded", "stopping", "holding"], fontsize=7)
ax[2].plot(t, res.u[k, 0], label="u1 guarded")
ax[2].plot(t, bare.u[k, 0], alpha=0.6, label="u1 unguarded")
ax[2].set_ylabel("V")
ax[2].legend(fontsize=7)
ax[3].plot(t, res.sigma[k] * 1e3, label="sigma guarded")
ax[3].plot(t, bare.sigma[k] * 1e3, alpha=0.6, label="sigma unguarded")
ax[3].set_ylabel("mm")
ax[3].set_xlabel("t, s")
ax[3].legend(fontsize=7)
fig.suptitle("diarc-tuned, 50 ms NaN burst on cylinder 1's velocity at 7.5 s (seed 1)", fontsize=9)
fig.tight_layout()
fig.savefig("docs/img/velocity-nan-burst.png", dpi=90)
