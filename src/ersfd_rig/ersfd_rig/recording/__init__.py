"""Recording in rosbag2's MCAP format (ROS 2 Jazzy): writer, reader, recover, replay timing.

ROS-free (the layer above physics): a recording is written, read, checked and recovered without
ROS. The reader decodes a message with its installed type when ROS is there
(:mod:`.installed_types`), else from the schema the file stores. What needs rclpy (the player,
the QoS and definition conversions) is on the ROS side, :mod:`ersfd_rig.ros`.
"""
from .definitions import DefinitionSource, MessageDefinition
from .errors import RecordingError
from .metadata import BagMetadata, TopicMetadata
from .qos import QosProfile
from .queued_writer import QueuedBagWriter
from .reader import BagReader, RawMessage, TopicInfo
from .writer import BagWriter, McapFileWriter

__all__ = ["BagMetadata", "BagReader", "BagWriter", "DefinitionSource", "McapFileWriter",
           "MessageDefinition", "QosProfile", "QueuedBagWriter", "RawMessage", "RecordingError",
           "TopicInfo", "TopicMetadata"]
