# The kernel bench's GPIO chip (docs/kernel-bench.md), run by `sh -e` after gpio-sim is
# loaded: one gpio-sim device with one bank of 8 lines, labelled and named as a Ball
# Blaster's header would be, made through configfs and set live. The guest tests find the
# chip through its label and the sysfs paths through the device's dev_name and the bank's
# chip_name.
d=/sys/kernel/config/gpio-sim/bench
mkdir $d
mkdir $d/bank0
echo 8 > $d/bank0/num_lines
echo touchline-bench > $d/bank0/label
n=0
for name in BALL_L BALL_R REAR FLOOR ROLLER LED "" SPARE; do
  mkdir $d/bank0/line$n
  [ -z "$name" ] || echo "$name" > $d/bank0/line$n/name   # line 6 stays unnamed
  n=$((n + 1))
done
echo 1 > $d/live
dev=$(cat $d/dev_name)
chip=$(cat $d/bank0/chip_name)
[ -e /dev/$chip ]
[ -e /sys/devices/platform/$dev/$chip/sim_gpio0/pull ]
echo "gpio-sim: $dev, /dev/$chip (touchline-bench, 8 lines)"
