<?xml version="1.0"?>
<!-- law_nav demo world: a small original map in the MacMahon XML schema (see README.md here).
     Cells run x 0-3 (right) and y 0-2 (down); 12 nodes, 13 halls. -->
<map name="Demo">
  <nodes>
    <node x="0" y="0" item="sofa"></node>
    <node x="1" y="0" item=""></node>
    <node x="2" y="0" item="lamp"></node>
    <node x="3" y="0" item=""></node>
    <node x="0" y="1" item=""></node>
    <node x="1" y="1" item="chair"></node>
    <node x="2" y="1" item=""></node>
    <node x="3" y="1" item="easel"></node>
    <node x="0" y="2" item="hatrack"></node>
    <node x="1" y="2" item=""></node>
    <node x="2" y="2" item="barstool"></node>
    <node x="3" y="2" item=""></node>
  </nodes>
  <edges>
    <edge node1="0,0" node2="1,0" wall="fish" floor="blue"></edge>
    <edge node1="1,0" node2="2,0" wall="fish" floor="blue"></edge>
    <edge node1="2,0" node2="3,0" wall="fish" floor="blue"></edge>
    <edge node1="0,0" node2="0,1" wall="tower" floor="brick"></edge>
    <edge node1="0,1" node2="0,2" wall="tower" floor="brick"></edge>
    <edge node1="1,0" node2="1,1" wall="butterfly" floor="concrete"></edge>
    <edge node1="1,1" node2="1,2" wall="butterfly" floor="concrete"></edge>
    <edge node1="3,0" node2="3,1" wall="tower" floor="grass"></edge>
    <edge node1="3,1" node2="3,2" wall="tower" floor="grass"></edge>
    <edge node1="0,2" node2="1,2" wall="butterfly" floor="wood"></edge>
    <edge node1="1,2" node2="2,2" wall="butterfly" floor="wood"></edge>
    <edge node1="2,2" node2="3,2" wall="fish" floor="yellow"></edge>
    <edge node1="1,1" node2="2,1" wall="fish" floor="gravel"></edge>
  </edges>
</map>
