<?xml version="1.0" encoding="UTF-8"?>
<!-- The ramp feeds only the acceleration lane acc_0; acc_0 has no successor (it ends at m2). -->
<connections>
    <connection from="up" to="acc" fromLane="0" toLane="1"/>
    <connection from="up" to="acc" fromLane="1" toLane="2"/>
    <connection from="ramp" to="acc" fromLane="0" toLane="0"/>
    <connection from="acc" to="down" fromLane="1" toLane="0"/>
    <connection from="acc" to="down" fromLane="2" toLane="1"/>
</connections>
