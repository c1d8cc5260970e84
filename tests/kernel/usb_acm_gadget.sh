# The kernel bench's USB serial gadget (docs/kernel-bench.md), run by `sh -e` in /tmp:
# an ACM function with the FTDI FT232H's ids (0403:6014) and a serial string, bound to
# dummy_hcd's UDC. The host side appears as /dev/ttyACM0 (cdc_acm), the gadget side as
# /dev/ttyGS0. The tests unbind and rebind it through $g/UDC (the path is in
# /run/usb-gadget, the UDC's name in /run/usb-udc) to unplug and replug the device.
g=/sys/kernel/config/usb_gadget/touchline
mkdir -p $g
echo 0x0403 > $g/idVendor
echo 0x6014 > $g/idProduct
mkdir -p $g/strings/0x409
echo TL-GADGET-1 > $g/strings/0x409/serialnumber
echo touchline > $g/strings/0x409/manufacturer
echo "ACM gadget" > $g/strings/0x409/product
mkdir -p $g/functions/acm.usb0 $g/configs/c.1/strings/0x409
echo acm > $g/configs/c.1/strings/0x409/configuration
ln -s $g/functions/acm.usb0 $g/configs/c.1/
udc=$(ls /sys/class/udc | head -n 1)
[ -n "$udc" ]
echo "$udc" > $g/UDC
echo $g > /run/usb-gadget
echo "$udc" > /run/usb-udc
for i in $(seq 1 50); do [ -e /dev/ttyACM0 ] && [ -e /dev/ttyGS0 ] && break; sleep 0.1; done
[ -e /dev/ttyACM0 ]
[ -e /dev/ttyGS0 ]
ls -l /dev/bus/usb/*/* || true
