<?xml version="1.0" encoding="UTF-8"?>
<!-- Two-lane roundabout: a two-lane ring of radius 25 m centred on the origin, four radial arms
     of 100 m with two-lane approaches and one-lane exits (see ../README.md). -->
<nodes>
    <node id="rE" x="25.0" y="0.0" type="priority"/>
    <node id="rN" x="0.0" y="25.0" type="priority"/>
    <node id="rW" x="-25.0" y="0.0" type="priority"/>
    <node id="rS" x="0.0" y="-25.0" type="priority"/>
    <node id="aE" x="125.0" y="0.0" type="priority"/>
    <node id="aN" x="0.0" y="125.0" type="priority"/>
    <node id="aW" x="-125.0" y="0.0" type="priority"/>
    <node id="aS" x="0.0" y="-125.0" type="priority"/>
</nodes>
