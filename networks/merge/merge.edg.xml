<?xml version="1.0" encoding="UTF-8"?>
<!-- Lanes spread to the right of each edge's line: on the main road lane 0 (right-most)
     is centred at y = -5.25, lane 1 at y = -1.75; the acceleration lane (acc_0) at y = -8.75. -->
<edges>
    <edge id="up" from="m0" to="m1" numLanes="2" speed="27.78" width="3.5" priority="3"/>
    <edge id="ramp" from="r0" to="m1" numLanes="1" speed="22.22" width="3.5" priority="2"
          shape="180.0,-68.0 300.0,-24.0 390.0,-8.75 400.0,-8.75"/>
    <edge id="acc" from="m1" to="m2" numLanes="3" speed="27.78" width="3.5" priority="3"/>
    <edge id="down" from="m2" to="m3" numLanes="2" speed="27.78" width="3.5" priority="3"/>
</edges>
