<?xml version="1.0" encoding="UTF-8"?>
<!-- Merge: a two-lane main road along the x axis (y = 0 is its left edge) with a one-lane
     on-ramp joining at m1 and a 180 m acceleration lane that ends at m2 (see ../README.md). -->
<nodes>
    <node id="m0" x="0.0" y="0.0" type="priority"/>
    <node id="m1" x="400.0" y="0.0" type="priority"/>
    <node id="m2" x="580.0" y="0.0" type="priority"/>
    <node id="m3" x="1000.0" y="0.0" type="priority"/>
    <node id="r0" x="180.0" y="-68.0" type="priority"/>
</nodes>
