#!/usr/bin/env bash
# The long runs at the paper's physics (issue 9's wall-time targets, issue 10's figures),
# one after another, each resumable: rerun this script to continue where it stopped (a
# finished run is only reopened).  Results in results/NAME, logs in results/NAME.log, one
# line per run with its wall time in results/paper_runs.txt.
#
#   bash experiments/paper_runs.sh            # all, in this order
#   bash experiments/paper_runs.sh fig12_v5   # one
cd "$(dirname "$0")/.."
declare -A RUNS=(
  [fig8_v5]="experiment=fig8 motor.body_radius=0"  # Figs. 8-9, four flagella, to 1 s
  [fig12_v5]="experiment=fig12 t_end=1.6 motor.body_radius=0"  # Figs. 12, 14; past 1.2 s for the return
  [fig13_v5]="experiment=fig13 motor.body_radius=0"  # Figs. 13 and 14, to 1.2 s
  [fig8_n2]="experiment=fig8 scene.n=2 motor.body_radius=0"  # Fig. 9, two flagella
  [fig8_n3]="experiment=fig8 scene.n=3 motor.body_radius=0"  # Fig. 9, three flagella
  # Figs. 8-9 with the motor's tether reaction kept out of the fluid (docs/results.md: the
  # bundle's flux is what is left of the point motor's and the filaments' opposite parts)
  [fig8_anchored]="experiment=fig8 motor.tether_reaction_on_fluid=false motor.body_radius=0"
  # ... and with it on a cell body of radius 1 um behind the motors (the four on its surface)
  [fig8_body]="experiment=fig8 motor.body_radius=1.0"
  [fig8_n1_body]="experiment=fig8 scene.n=1 motor.body_radius=1.0"
  [fig8_n2_body]="experiment=fig8 scene.n=2 motor.body_radius=1.0"   # Fig. 9's trend over n
  [fig8_n3_body]="experiment=fig8 scene.n=3 motor.body_radius=1.0"
  # Figs. 12-14 at the quick preset (issue 11: every experiment to its end), point motor and body
  # (the multi-flagella experiments' motors are on a cell body since session 14: the runs of
  # the point motor say motor.body_radius=0, those of the body keep saying 1.0)
  [fig12_quick]="experiment=fig12 resolution=quick t_end=1.6 motor.body_radius=0"
  [fig13_quick]="experiment=fig13 resolution=quick motor.body_radius=0"
  [fig12_quick_body]="experiment=fig12 resolution=quick t_end=1.6 motor.body_radius=1.0"
  [fig13_quick_body]="experiment=fig13 resolution=quick motor.body_radius=1.0"
  [fig8_quick_body]="experiment=fig8 resolution=quick motor.body_radius=1.0"  # the new default, to 1 s
  # Figs. 12-14 at the paper's physics with the cell body (the experiments' default)
  [fig12_body]="experiment=fig12 t_end=1.6 motor.body_radius=1.0"
  [fig13_body]="experiment=fig13 motor.body_radius=1.0"
  # Fig. 10's corners at the paper's physics (the hook in 2, 4 and 6 segments), cell body
  [fig10_L060_a10]="experiment=fig10 flagellum.hook.length=0.06 flagellum.hook.bend_ratio=0.1"
  [fig10_L060_a80]="experiment=fig10 flagellum.hook.length=0.06 flagellum.hook.bend_ratio=0.0125"
  [fig10_L180_a10]="experiment=fig10 flagellum.hook.length=0.18 flagellum.hook.bend_ratio=0.1"
  [fig10_L180_a80]="experiment=fig10 flagellum.hook.length=0.18 flagellum.hook.bend_ratio=0.0125"
)
ORDER=(fig8_v5 fig12_v5 fig8_anchored fig13_v5 fig8_n1_body fig8_body fig8_n2 fig8_n3)
for name in "${@:-${ORDER[@]}}"; do
  start=$(date +%s)
  # the flux through several disks besides the default's (docs/results.md, Figs. 8-9)
  # shellcheck disable=SC2086
  flagsim ${RUNS[$name]} output.progress=false output.flush_every=2 'output.flux.radii=[0.5,2,3,5]' \
    hydra.run.dir="results/$name" resume=true \
    >> "results/$name.log" 2>&1
  rc=$?
  echo "$name rc=$rc wall_s=$(( $(date +%s) - start )) ended $(date -u +%FT%H:%M) commit $(git rev-parse --short HEAD)" \
    >> results/paper_runs.txt
done
